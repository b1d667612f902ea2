"""``summary.csv``: a row per input of a batch, written atomically, read back by ``--resume``."""

import csv
import io
from dataclasses import asdict, dataclass, fields

from ..files import read_text
from ..formats.atomic import write_text
from .inputs import BatchError

OK, ERROR = "ok", "error"


@dataclass(frozen=True)
class Row:
    """One input's outcome.

    Attributes
    ----------
    file : str
        The input as the batch found it.
    status : {'ok', 'error'}
    error : str
        Why it failed ('' when ok).
    frames : int or None
        Frames of the take (None when it could not be read).
    joints_solved : int or None
        Joints of the figure solved (of its solvable joints), for the take's job.
    seconds : float or None
        Wall time of the take's job, reading to writing.
    result : str
        The job's JSON under the output folder ('' when none).
    group : str
        The job's name (its result's path without suffix).
    worst_std_error_mm : float or None
        The largest std_error among the solved joints, millimetres.
    median_data_share : float or None
        The median share of the data in the solved joints' fused centres (0..1).
    warnings : str
        The take's and the solve's warnings, '; '-joined.
    """

    file: str
    status: str
    error: str = ""
    frames: int = None
    joints_solved: int = None
    seconds: float = None
    result: str = ""
    group: str = ""
    worst_std_error_mm: float = None
    median_data_share: float = None
    warnings: str = ""


COLUMNS = tuple(f.name for f in fields(Row))
_INTS = ("frames", "joints_solved")
_FLOATS = ("seconds", "worst_std_error_mm", "median_data_share")


def write(path, rows):
    """Write the rows as CSV with a header of :data:`COLUMNS`, atomically.

    Parameters
    ----------
    path : Path
    rows : list of Row

    Raises
    ------
    WriteError
        When the file cannot be written (an old summary is kept).
    """
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _cell(v) for k, v in asdict(row).items()})
    write_text(path, buffer.getvalue())


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return value


def read(path):
    """The rows of a summary this module wrote, by file.

    Parameters
    ----------
    path : Path

    Returns
    -------
    dict of str to Row

    Raises
    ------
    BatchError
        When the header is not :data:`COLUMNS` or a row's number or status is malformed (the
        message names the line).
    CoreError
        When the file cannot be read.
    """
    reader = csv.DictReader(io.StringIO(read_text(path)))
    if tuple(reader.fieldnames or ()) != COLUMNS:
        raise BatchError(f"{path}: line 1: expected the columns {','.join(COLUMNS)}; delete it or run without "
                         "--resume")
    rows = {}
    for record in reader:
        try:
            if None in record or None in record.values():
                raise ValueError(f"a row of other than {len(COLUMNS)} cells")
            if record["status"] not in (OK, ERROR):
                raise ValueError(f"status {record['status']!r}")
            values = {k: ((int(v) if k in _INTS else float(v)) if v else None) if k in _INTS + _FLOATS else v
                      for k, v in record.items()}
        except (ValueError, TypeError) as exc:
            raise BatchError(f"{path}: line {reader.line_num}: expected a row of numbers and ok/error, got "
                             f"{exc}; delete it or run without --resume") from None
        rows[record["file"]] = Row(**values)
    return rows
