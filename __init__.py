"""Rotation Points: joint centres and skeletons from optical motion capture, in closed form."""

import bpy

from . import operators, ui
from .blender import cli, state

classes = operators.classes + ui.classes


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    ui.register_properties()
    operators.register_menus()
    cli.register()
    state.register()


def unregister():
    state.unregister()
    cli.unregister()
    operators.unregister_menus()
    ui.unregister_properties()
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
