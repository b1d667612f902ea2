"""``python -m core batch``: a library of takes solved on Dask, a result and a summary row per
input, resumable, with a report."""

import functools
import json
import os
import sys
import time
from dataclasses import asdict, replace
from pathlib import Path

from .. import solving
from ..files import read_text
from ..formats.atomic import write_text
from . import engine, inputs, job, report, summary
from .inputs import BatchError
from .progress import Bar, clock
from .summary import ERROR, Row

SETTINGS = "batch.json"
SUMMARY_EVERY = 2.0
"""Seconds between rewrites of summary.csv while a batch runs (an interrupted batch keeps it)."""


def _writable(out, given):
    """Say why the output folder cannot be made or written, before anything is solved (nothing is
    made here: the first result makes it)."""
    existing = next(p for p in (out, *out.parents) if p.exists())
    if not existing.is_dir():
        raise BatchError(f"batch: --out {given}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise BatchError(f"batch: --out {given}: {existing} is not writable")


def main(args, options):
    """Run a batch from the parsed command line.

    Parameters
    ----------
    args : argparse.Namespace
        inputs, out, workers, scheduler, resume, npz, group.
    options : SolveOptions
        Applied to every job.

    Returns
    -------
    int
        0 when every input solved, 2 when any failed, 130 when interrupted.

    Raises
    ------
    CoreError
        Bad options or inputs, an unusable output folder or cluster (nothing solved).
    """
    out = Path(args.out).absolute()
    options = _absolute(options)
    solving.read_inputs(options)
    todo = inputs.jobs(inputs.collect(args.inputs), args.group)
    _writable(out, args.out)
    settings = json.loads(json.dumps({"options": asdict(options), "group": args.group, "npz": bool(args.npz)}))
    kept = _kept(out, todo, settings) if args.resume else {}
    rows = dict(kept)
    pending = [j for j in todo if j.files[0] not in kept]
    bar = Bar(sum(len(j.files) for j in todo))
    if kept:
        bar.keep(len(kept), sum(r.status == ERROR for r in kept.values()),
                    f"batch: {len(kept)} input(s) kept from the earlier run in {out}")
    call = functools.partial(job.run, options=options, out=str(out), npz=bool(args.npz))
    start, written = time.monotonic(), None
    try:
        finished = engine.execute(call, pending, workers=args.workers, scheduler=args.scheduler) if pending else ()
        for done, result, error in finished:
            result = result if error is None else _crashed(done, error)
            rows.update((r.file, r) for r in result)
            failed = [r for r in result if r.status == ERROR]
            bar.advance(len(result), len(failed), f"batch: error: {done.name}: {failed[0].error}" if failed else None)
            if written is None or time.monotonic() - written > SUMMARY_EVERY:
                _save(out, settings, _ordered(todo, rows))
                written = time.monotonic()
    except KeyboardInterrupt:
        _save(out, settings, _ordered(todo, rows))
        print(f"batch: interrupted; {len(rows)} of {bar.total} inputs in {out / 'summary.csv'}, --resume goes on",
              file=sys.stderr)
        return 130
    final = _ordered(todo, rows)
    _save(out, settings, final)
    report.write(out / "summary.html", final, todo, out)
    bad = sum(r.status == ERROR for r in final)
    print(f"batch: {len(final) - bad} ok, {bad} failed of {len(final)} inputs ({len(kept)} kept) in "
          f"{clock(time.monotonic() - start)}; wrote {out / 'summary.csv'} and {out / 'summary.html'}",
          file=sys.stderr)
    return 2 if bad else 0


def _save(out, settings, rows):
    """The settings and the summary so far: what --resume reads."""
    write_text(out / SETTINGS, json.dumps(settings, indent=1) + "\n")
    summary.write(out / "summary.csv", rows)


def _absolute(options):
    def resolved(path):
        return str(Path(path).resolve()) if path else path
    return replace(options, figure=resolved(options.figure), markerset=resolved(options.markerset),
                   correlation=resolved(options.correlation))


def _crashed(done, error):
    reason = " ".join(f"unexpected error in the worker (please report it): {type(error).__name__}: {error}".split())
    return [Row(file, ERROR, reason, group=done.name) for file in done.files]


def _ordered(todo, rows):
    return [rows[f] for j in todo for f in j.files if f in rows]


def _kept(out, todo, settings):
    """The earlier run's rows of the jobs that need no new solve."""
    previous = out / SETTINGS
    if previous.is_file():
        try:
            before = json.loads(read_text(previous))
        except ValueError:
            raise BatchError(f"{previous}: not the JSON a batch writes; delete it or run without --resume") from None
        if before != settings:
            changed = sorted(k for k in set(before) | set(settings) if before.get(k) != settings.get(k))
            raise BatchError(f"batch --resume: {out} was solved with other settings ({', '.join(changed)} changed); "
                             "run without --resume to solve everything again, or give another --out")
    table = out / "summary.csv"
    if not table.is_file():
        return {}
    rows, since = summary.read(table), os.stat(table).st_mtime_ns
    kept = {}
    for j in todo:
        mine = [rows.get(f) for f in j.files]
        if any(r is None or r.group != j.name for r in mine):
            continue
        newest = max(os.stat(p).st_mtime_ns for p in j.paths)
        results = job.outputs(out, j, settings["npz"])
        fresh = all(p.is_file() and os.stat(p).st_mtime_ns > newest for p in results)
        if (fresh if mine[0].status == summary.OK else since > newest):
            kept.update((r.file, r) for r in mine)
    return kept
