"""How every operator runs its loader: in a transaction, errors as reports, with progress."""

import contextlib

import bpy

from ..core.cli import progress as say
from ..core.errors import CoreError
from .transaction import rollback


@contextlib.contextmanager
def progress(context, steps=100):
    """A callable ``step(message)``: the window manager's progress in the UI, a line on stderr
    in background runs (where the window manager's progress draws nothing)."""
    wm = context.window_manager
    count = [0]
    wm.progress_begin(0, steps)

    def step(message):
        count[0] += 1
        wm.progress_update(min(count[0], steps))
        if bpy.app.background:
            say(message)
    try:
        yield step
    finally:
        wm.progress_end()


# Warnings reported in background runs, in order (the command line prints them on stderr as they
# come and counts them at the end).
WARNINGS = []
# More warnings than this from one operator are reported as one line of counts per kind, each in
# full in the Info log.
MAX_WARNING_LINES = 3


def warning_kind(text):
    """What a warning says, without the name it is about and its numbers: 'LeftAnkle: low range
    of motion (12 degrees)' -> 'low range of motion (# degrees)'."""
    import re
    head, sep, rest = text.partition(": ")
    if sep and " " not in head:
        text = rest
    return re.sub(r"-?\d+(\.\d+)?", "#", text)


def collapsed(warnings):
    """One line of counts per kind for many warnings, most frequent first."""
    counts = {}
    for w in warnings:
        kind = warning_kind(w)
        counts[kind] = counts.get(kind, 0) + 1
    parts = [f"{n} x {kind if len(kind) <= 70 else kind[:67] + '...'}"
             for kind, n in sorted(counts.items(), key=lambda kv: -kv[1])]
    return f"{len(warnings)} warnings (each in the Info log): " + "; ".join(parts)


def run(op, context, loader, keywords, done, details=None):
    """Call ``loader(context, **keywords)`` in a transaction; report errors and warnings.

    A loader returns a result, or ``(result, warnings)``; ``done(result)`` is the INFO line,
    after the lines of ``details(result)`` (for the Info log).
    """
    try:
        with rollback(context):
            result = loader(context, **keywords)
    except CoreError as exc:
        op.report({'ERROR'}, str(exc))
        return {'CANCELLED'}
    warnings = ()
    if isinstance(result, tuple) and len(result) == 2 and isinstance(result[1], list):
        result, warnings = result
    many = len(warnings) > MAX_WARNING_LINES
    if many:
        op.report({'WARNING'}, collapsed(warnings))
    for warning in warnings:
        op.report({'INFO'} if many else {'WARNING'}, warning)
        if bpy.app.background:
            WARNINGS.append(warning)
            say(f"warning: {warning}")
    for line in details(result) if details is not None else ():
        op.report({'INFO'}, line)
    op.report({'INFO'}, done(result))
    return {'FINISHED'}


class ViewportDrop:
    """FileHandler mixin: files dropped on the 3D viewport."""

    @classmethod
    def poll_drop(cls, context):
        return context.area is not None and context.area.type == 'VIEW_3D'
