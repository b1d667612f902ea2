"""The sidebar panel and its scene properties."""

from . import panel, properties

classes = properties.classes + panel.classes


def register_properties():
    properties.register()


def unregister_properties():
    properties.unregister()
