"""Operators: thin bpy wrappers around ``core`` and ``blender``; one concern per module."""

import bpy

from . import bake, bone_map, exports, figure_io, import_c3d, solve, taylor

_modules = (import_c3d, figure_io, solve, bake, bone_map, taylor, exports)
classes = tuple(cls for module in _modules for cls in module.classes)
menus = tuple(entry for module in _modules for entry in getattr(module, "menus", ()))


def register_menus():
    for menu_name, func in menus:
        getattr(bpy.types, menu_name).append(func)


def unregister_menus():
    for menu_name, func in reversed(menus):
        getattr(bpy.types, menu_name).remove(func)
