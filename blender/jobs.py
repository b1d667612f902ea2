"""Long work off Blender's main thread, so Esc can cancel it: a :class:`Job` runs pure ``core``
work on a thread and hands its progress messages to the modal operator that polls it; a
:class:`ModalRun` is that operator's side (start, timer ticks, Esc), kept apart from the operator
class so it can be driven without a window."""

import threading

import bpy

from ..core.errors import CoreError
from .oprun import Progress

TICK_SECONDS = 0.1
"""The modal operator's timer: progress is redrawn this often (inside the 0.5 s a user waits)."""


class Cancelled(Exception):
    """Raised inside a job's work by its progress callback once the job is cancelled."""


class Job:
    """``work(progress)`` on a thread; ``progress(message=None)`` is how the work reports, and
    where a cancelled job stops (it raises :class:`Cancelled`).

    Parameters
    ----------
    work : callable
        Touches no Blender data (the thread is not Blender's).
    """

    def __init__(self, work):
        self._work = work
        self._cancel = threading.Event()
        self._lock = threading.Lock()
        self._messages = []
        self._result = self._error = None
        self._thread = threading.Thread(target=self._run, name="rotation_points job", daemon=True)

    def start(self):
        self._thread.start()
        return self

    def _run(self):
        try:
            self._result = self._work(self._progress)
        except BaseException as exc:      # handed to the main thread by outcome(), never lost
            self._error = exc

    def _progress(self, message=None):
        if self._cancel.is_set():
            raise Cancelled()
        with self._lock:
            self._messages.append(message)

    def cancel(self):
        """Ask the work to stop at its next progress report."""
        self._cancel.set()

    @property
    def cancelled(self):
        return self._cancel.is_set()

    def poll(self):
        """(finished, the progress messages reported since the last poll)."""
        with self._lock:
            messages, self._messages = self._messages, []
        return not self._thread.is_alive(), messages

    def outcome(self):
        """The work's result, once it has ended (waits for it); raises what the work raised."""
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._result


class ModalRun:
    """One modal run of an operator: the scene read before (``prepared``, main thread), ``work(
    prepared, progress)`` as a :class:`Job`, ``finish(context, result)`` applying the result (main
    thread; it returns the operator's result set). The operator forwards its events to
    :meth:`event`.

    Parameters
    ----------
    op : bpy.types.Operator
        For its label and reports.
    steps : int
        Progress reports the work makes in all.
    work, finish : callable
    """

    def __init__(self, op, steps, work, finish):
        self.op, self.steps, self.work, self.finish = op, steps, work, finish
        self.job = self.progress = None

    def start(self, context, prepared):
        self.progress = Progress(context, self.op.bl_label, self.steps)
        self.progress.stage("running (Esc cancels)")
        self.job = Job(lambda report: self.work(prepared, report)).start()

    def event(self, context, kind):
        """The operator's answer to an event of type ``kind``: Esc cancels (nothing of the work
        reaches the scene), a timer redraws the progress and, once the work has ended, applies it;
        anything else passes through (the interface stays live)."""
        if kind == 'ESC':
            self.job.cancel()
            try:
                self.job.outcome()
            except (Cancelled, CoreError):
                pass
            finally:
                self.close()
            self.op.report({'WARNING'}, f"{self.op.bl_label} cancelled: the scene is as it was")
            return {'CANCELLED'}
        if kind != 'TIMER':
            return {'PASS_THROUGH'}
        finished, messages = self.job.poll()
        for message in messages:
            self.progress.step(message)
        if not finished:
            return {'RUNNING_MODAL'}
        self.close()
        try:
            result = self.job.outcome()
        except CoreError as exc:
            self.op.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        return self.finish(context, result)

    def close(self):
        if self.progress is not None:
            self.progress.close()
            self.progress = None


class ModalOperator:
    """An operator mixin: invoked from the interface, ``prepare(context)`` reads the scene (main
    thread; a CoreError is reported), ``work(prepared, progress)`` runs as a :class:`Job` while
    Blender stays live and Esc cancels it, and ``finish(context, prepared, result)`` applies the
    result (main thread) and returns the result set; from a script or in background runs it
    executes at once. ``work_steps`` is how many progress reports the work makes."""

    work_steps = 32

    def invoke(self, context, event):
        if not modal_allowed(context):
            return self.execute(context)
        try:
            prepared = self.prepare(context)
        except CoreError as exc:
            self.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        self._run = ModalRun(self, self.work_steps, type(self).work,
                             lambda context, result: self.finish(context, prepared, result))
        self._run.start(context, prepared)
        self._timer = context.window_manager.event_timer_add(TICK_SECONDS, window=context.window)
        context.window_manager.modal_handler_add(self)
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        answer = self._run.event(context, event.type)
        if answer & {'FINISHED', 'CANCELLED'}:
            context.window_manager.event_timer_remove(self._timer)
        return answer


def modal_allowed(context):
    """Whether an operator invoked here can run modally: a window to take Esc from, not a
    background run."""
    return not bpy.app.background and context.window is not None
