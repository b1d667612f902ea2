"""Blender-side helpers shared by the operators: animation writing, transactions, scene builders."""
