"""What an operator needs from the scene, checked by its ``poll``: a greyed-out button says why
(``poll_message_set``), and a script's call fails with the same words."""

from ..blender import state
from ..blender.figure import figure_armature, target_armature
from ..blender.markers import takes

NO_TAKE = "no capture in the scene: import a C3D file first"
NO_SOLVE = ("no current solve of the scene's takes: press Solve (none yet, the takes changed, "
            "or the file was opened since the last one)")
NO_FIGURE = "no imported figure in the scene (Add Figure first)"
NO_ARMATURE = "no armature to export: bake first"


def take(context):
    return None if takes(context.scene) else NO_TAKE


def solve(context):
    colls = takes(context.scene)
    if not colls:
        return NO_TAKE
    return None if state.current_solve(context.scene, state.takes_identity(colls)) is not None else NO_SOLVE


def figure(context):
    return None if figure_armature(context.scene) is not None else NO_FIGURE


def armature(context):
    return None if target_armature(context) is not None else NO_ARMATURE


class Requires:
    """Operator mixin: ``requires`` is a tuple of the checks above, in order."""

    requires = ()

    @classmethod
    def poll(cls, context):
        for check in cls.requires:
            reason = check(context)
            if reason:
                cls.poll_message_set(reason)
                return False
        return True
