"""``summary.html``: a batch's takes, their status and quality, and each subject's bone lengths
across its takes with the outliers marked (plots where matplotlib is installed)."""

import base64
import html
import io
import json

import numpy as np

from .. import tolerances as tol
from ..errors import CoreError
from ..files import read_text
from ..formats.atomic import write_text
from .summary import ERROR

_STYLE = """body{font:14px system-ui,sans-serif;margin:2em}table{border-collapse:collapse;margin:1em 0}
td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}td.l,th.l{text-align:left}
tr.error td{background:#fde2e2}td.outlier{background:#f8b4b4;font-weight:bold}.small{color:#666}"""


def bones(solution):
    """Bone lengths of a solution: from each solved joint to the solved joints of its segment's
    children, in that segment's marker frame (none from a fixed joint: its segment may have no
    markers, and its centres no frame of their own).

    Parameters
    ----------
    solution : dict
        As ``solve --json`` writes it.

    Returns
    -------
    dict of str to float
        ``'LeftHip-LeftKnee'``: metres, in the joints' order.
    """
    joints = [j for j in solution["joints"] if j["solved"]]
    proximal = {j["segment"]: j for j in joints if j["kind"] != "fixed"}
    out = {}
    for child in joints:
        parent = proximal.get(child["parent"])
        if parent is not None and child["center_in_parent"] is not None and parent["center_in_child"] is not None:
            d = np.subtract(child["center_in_parent"], parent["center_in_child"])
            out[f"{parent['name']}-{child['name']}"] = float(np.linalg.norm(d))
    return out


def outliers(lengths):
    """The takes whose length stands out among a subject's (see tolerances.BONE_OUTLIER_Z).

    Parameters
    ----------
    lengths : dict of str to float
        Take name: metres.

    Returns
    -------
    set of str
    """
    if len(lengths) < tol.BONE_OUTLIER_TAKES:
        return set()
    values = np.array(list(lengths.values()))
    median = np.median(values)
    mad = np.median(np.abs(values - median))
    far = np.abs(values - median) > tol.BONE_OUTLIER_FLOOR
    z = np.where(mad > 0, 0.6745 * np.abs(values - median) / np.where(mad > 0, mad, 1), np.inf)
    return {name for name, is_far, zk in zip(lengths, far, z) if is_far and zk > tol.BONE_OUTLIER_Z}


def write(path, rows, jobs, out):
    """Write the report.

    Parameters
    ----------
    path : Path
    rows : list of Row
        The summary's rows.
    jobs : list of Job
        The batch's jobs (their subjects group the bone lengths).
    out : Path
        The output folder the rows' results are under.

    Raises
    ------
    WriteError
        When the file cannot be written.
    """
    status = {r.group: r.status for r in rows}
    subjects = {}
    for job in jobs:
        if status.get(job.name) != ERROR and job.name in status:
            subjects.setdefault(job.subject, {})[job.name] = _bones_of(out / f"{job.name}.json")
    bad = sum(r.status == ERROR for r in rows)
    parts = [f"<!doctype html><meta charset=utf-8><title>Rotation Points batch</title><style>{_STYLE}</style>",
             f"<h1>Rotation Points batch</h1><p>{len(rows)} inputs: {len(rows) - bad} ok, {bad} failed. "
             f"Results in {html.escape(str(out))}.</p>", _takes(rows)]
    parts += [_subject(name, takes) for name, takes in subjects.items() if any(takes.values())]
    write_text(path, "\n".join(parts) + "\n")


def _bones_of(path):
    try:
        return bones(json.loads(read_text(path)))
    except (CoreError, ValueError, KeyError, TypeError):
        return {}


def _takes(rows):
    head = ("file", "status", "frames", "joints solved", "worst std_error mm", "data share %", "seconds",
            "error or warnings")
    out = ["<h2>Takes</h2><table><tr>" + "".join(f"<th class=l>{h}</th>" for h in head) + "</tr>"]
    for r in rows:
        share = None if r.median_data_share is None else r.median_data_share * 100
        cells = [(r.file, "l"), (r.status, "l"), (r.frames, ""), (r.joints_solved, ""),
                 (_number(r.worst_std_error_mm, 1), ""), (_number(share, 0), ""), (_number(r.seconds, 2), ""),
                 (r.error or r.warnings, "l small")]
        out.append(f"<tr class={r.status}>" + "".join(
            f"<td class='{c}'>{html.escape('' if v is None else str(v))}</td>" for v, c in cells) + "</tr>")
    return "\n".join(out) + "</table>"


def _number(value, digits):
    return None if value is None else f"{value:.{digits}f}"


def _subject(name, takes):
    names = sorted({b for lengths in takes.values() for b in lengths}, key=_order(takes))
    marked = {b: outliers({t: lengths[b] for t, lengths in takes.items() if b in lengths}) for b in names}
    out = [f"<h2>Subject {html.escape(name)}: bone lengths (mm)</h2>", _plot(takes, names, marked),
           "<table><tr><th class=l>take</th>" + "".join(f"<th>{html.escape(b)}</th>" for b in names) + "</tr>"]
    for take, lengths in takes.items():
        cells = "".join(f"<td class={'outlier' if take in marked[b] else 'n'}>"
                        f"{lengths[b] * 1000:.0f}</td>" if b in lengths else "<td></td>" for b in names)
        out.append(f"<tr><td class=l>{html.escape(take)}</td>{cells}</tr>")
    return "\n".join(out) + "</table>"


def _order(takes):
    first = {}
    for lengths in takes.values():
        for b in lengths:
            first.setdefault(b, len(first))
    return first.get


def _plot(takes, names, marked):
    """Each take's bones against the subject's median, as an embedded PNG (a note without matplotlib)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        from matplotlib import pyplot
    except ImportError:
        return "<p class=small>(plots need matplotlib)</p>"
    fig, ax = pyplot.subplots(figsize=(max(4.0, 0.5 * len(names)), 3.0), dpi=100)
    for k, b in enumerate(names):
        values = {t: lengths[b] for t, lengths in takes.items() if b in lengths}
        median = np.median(list(values.values()))
        for t, v in values.items():
            ax.plot(k, (v - median) * 1000, "o", color="red" if t in marked[b] else "0.3", ms=4)
    ax.axhline(0, color="0.7", lw=0.8)
    ax.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("mm from median")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    pyplot.close(fig)
    return f"<img alt='bone lengths' src='data:image/png;base64,{base64.b64encode(buffer.getvalue()).decode()}'>"

