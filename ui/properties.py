"""Scene settings of the Rotation Points sidebar (``scene.rotation_points``)."""

import bpy
from bpy.props import BoolProperty, PointerProperty


class RotationPointsSettings(bpy.types.PropertyGroup):
    show_takes: BoolProperty(name="Show Takes", default=True,
                             description="List the imported captures in the sidebar")


def register():
    bpy.types.Scene.rotation_points = PointerProperty(type=RotationPointsSettings)


def unregister():
    del bpy.types.Scene.rotation_points


classes = (RotationPointsSettings,)
