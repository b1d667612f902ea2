"""One job of a batch, run in a Dask worker: read, solve and write as ``python -m core solve``
does, and return the job's summary rows. Bad input is a row, never an exception."""

import contextlib
import os
import time
from pathlib import Path

import numpy as np

from .. import solving
from ..errors import CoreError
from .summary import ERROR, OK, Row

_INPUTS = {}


def outputs(out, job, npz):
    """The files a job writes.

    Parameters
    ----------
    out : str or Path
        The batch's output folder.
    job : Job
    npz : bool

    Returns
    -------
    list of Path
        The JSON, then the NPZ when asked for.
    """
    stem = Path(out) / job.name
    return [stem.with_name(stem.name + ".json")] + ([stem.with_name(stem.name + ".npz")] if npz else [])


def run(job, options, out, npz):
    """Solve a job and write its results, removing an earlier run's results when it fails.

    Parameters
    ----------
    job : Job
    options : SolveOptions
    out : str
        The batch's output folder.
    npz : bool
        Also write the per-frame NPZ.

    Returns
    -------
    list of Row
        One per take of the job, in its order.
    """
    start = time.perf_counter()
    caps, notes = [], []
    files = outputs(out, job, npz)
    try:
        inputs = _inputs(options)
        caps = solving.read_captures(job.paths, notes.append)
        solution = solving.solve(caps, inputs, options)
        why = solving.unsolved(solution)
        if why is not None and notes:
            why = f"{why} ({'; '.join(notes)})"
        if why is None:
            solving.write_json(files[0], solution)
            if npz:
                solving.write_npz(files[1], solution)
    except CoreError as exc:
        solution, why = None, str(exc)
    if why is not None:
        for path in files:
            with contextlib.suppress(FileNotFoundError):
                os.remove(path)
    seconds = time.perf_counter() - start
    return _rows(job, caps, solution, why, notes, seconds, files[0].relative_to(out).as_posix())


def _inputs(options):
    """The figure, marker set and correlation, read once per worker process while unchanged."""
    names = [p for p in (options.figure, options.markerset, options.correlation) if p]
    key = (options, tuple(os.stat(p).st_mtime_ns if os.path.exists(p) else None for p in names))
    if key not in _INPUTS:
        _INPUTS.clear()
        _INPUTS[key] = solving.read_inputs(options)
    return _INPUTS[key]


def _rows(job, caps, solution, why, notes, seconds, result):
    frames = [len(c.positions) for c in caps] + [None] * (len(job.files) - len(caps))
    if solution is not None:
        frames = [len(t.origins) for t in solution.takes]
    if why is not None:
        return [Row(file, ERROR, why, n, group=job.name, seconds=seconds, warnings="; ".join(notes))
                for file, n in zip(job.files, frames)]
    solved = [j for j in solution.joints if j.solved and j.kind != "fixed"]
    shares = [j.data_share for j in solved if np.isfinite(j.data_share)]
    ses = [j.std_error for j in solved if np.isfinite(j.std_error)]
    common = dict(joints_solved=len(solved), seconds=seconds, result=result, group=job.name,
                  worst_std_error_mm=max(ses) * 1000 if ses else None,
                  median_data_share=float(np.median(shares)) if shares else None,
                  warnings="; ".join(notes + list(solution.warnings)))
    return [Row(file, OK, frames=n, **common) for file, n in zip(job.files, frames)]
