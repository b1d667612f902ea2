"""How every operator runs its loader: in a transaction, errors as reports, with progress."""

import contextlib
import inspect
import time
from typing import NamedTuple

import bpy

from ..core.cli import progress as say
from ..core.errors import CoreError
from .transaction import rollback


class Loaded(NamedTuple):
    """What a loader gives an operator: its value and the warnings to report.

    Attributes
    ----------
    value : object
    warnings : list of str
    """

    value: object
    warnings: list


UPDATE_SECONDS = 0.1
"""The progress cursor and status text are redrawn at most this often (well inside the 0.5 s a
user waits before wondering)."""


class Progress:
    """One operator's progress: Blender's progress cursor and a status-bar text in the UI, a line
    per stage on stderr in background runs.

    Parameters
    ----------
    context : bpy.types.Context
    label : str
        The operator's name, first in the status text.
    steps : int
        Steps in all (``step`` calls); more are allowed and clamp at the end.
    """

    def __init__(self, context, label, steps=100):
        self.wm, self.label, self.steps = context.window_manager, label, max(int(steps), 1)
        self.workspace = getattr(context, "workspace", None)
        self.done, self.text, self.shown = 0, "", 0.0
        self.wm.progress_begin(0, 100)

    def stage(self, text):
        """A new stage: said at once (a stderr line in background runs)."""
        self.text = text
        if bpy.app.background:
            say(f"{self.label}: {text}")
        self._show(force=True)

    def step(self, message=None, count=1, quiet=False):
        """``count`` steps done; ``message`` (optional) becomes the stage text, said on stderr in
        background runs unless ``quiet`` (a step of many, such as a frame)."""
        self.done += count
        if message is not None:
            self.text = message
            if bpy.app.background and not quiet:
                say(message)
        self._show()

    def _show(self, force=False):
        now = time.monotonic()
        if not force and now - self.shown < UPDATE_SECONDS:
            return
        self.shown = now
        percent = 100 * min(self.done, self.steps) // self.steps
        self.wm.progress_update(percent)
        if self.workspace is not None:
            self.workspace.status_text_set(f"{self.label}: {self.text} ({percent}%)")

    def close(self):
        self.wm.progress_end()
        if self.workspace is not None:
            self.workspace.status_text_set(None)


class Quiet:
    """A Progress that shows nothing: the default of loaders called outside an operator."""

    steps = 1

    def stage(self, text):
        return None

    def step(self, message=None, count=1, quiet=False):
        return None


QUIET = Quiet()


@contextlib.contextmanager
def progress(context, steps=100, label="Rotation Points"):
    """A :class:`Progress` for the block, closed however it ends."""
    p = Progress(context, label, steps)
    try:
        yield p
    finally:
        p.close()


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

    A loader returns a result, or a :class:`Loaded` with warnings; ``done(result)`` is the INFO line,
    after the lines of ``details(result)`` (for the Info log). A loader with a ``progress``
    parameter gets the operator's :class:`Progress`.
    """
    try:
        with rollback(context), progress(context, label=op.bl_label) as shown:
            if "progress" in inspect.signature(loader).parameters:
                keywords = dict(keywords, progress=shown)
            result = loader(context, **keywords)
    except CoreError as exc:
        op.report({'ERROR'}, str(exc))
        return {'CANCELLED'}
    warnings = ()
    if isinstance(result, Loaded):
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
