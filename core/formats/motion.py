"""Motion files ("Save Motion" / "Get Motion", docs/FORMATS.md) and joint-angle tables ("Save Data")."""

import re
from pathlib import Path

import numpy as np

from ..errors import CoreError, FormatError
from ..files import read_text
from ..model.expansion import Expansion
from .atomic import write_text


def _tokens(path, text):
    out = []
    for number, line in enumerate(text.splitlines(), start=1):
        line = re.split(r"//|#", line, maxsplit=1)[0]
        out.extend((tok, number) for tok in line.split())
    return out


def read(path):
    """Read a motion file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    (str, str, list of Expansion)
        The motion's name, the figure's name and the expansions.

    Raises
    ------
    FormatError
        Naming the file and token: a missing keyword, a count or number that is not one.
    """
    path = Path(path)
    toks = _tokens(path, read_text(path))
    pos = 0

    def take(what):
        nonlocal pos
        if pos >= len(toks):
            last = toks[-1][1] if toks else 1
            raise FormatError(path, f"line {last}", f"{what}, but the file ends")
        pos += 1
        return toks[pos - 1]

    def keyword(name):
        tok, line = take(name)
        if tok.upper() != name:
            raise FormatError(path, f"line {line}", f"{name}, got {tok!r}")

    def number(what, kind=float):
        tok, line = take(what)
        try:
            value = kind(tok)
        except ValueError:
            raise FormatError(path, f"line {line}", f"{what} as a number, got {tok!r}") from None
        if not np.isfinite(value):
            raise FormatError(path, f"line {line}", f"{what} as a finite number, got {tok!r}")
        return value

    keyword("MOTION")
    name = take("the motion name")[0]
    keyword("FIGURE")
    figure = take("the figure name")[0]
    keyword("EXPANSIONS")
    count_line = toks[pos][1] if pos < len(toks) else 1
    count = number("the expansion count", int)
    if count < 0 or count > len(toks):
        raise FormatError(path, f"line {count_line}", f"an expansion count the file can hold, got {count}")
    expansions = []
    for _ in range(count):
        keyword("EXPANSION")
        seg, dof = number("the segment index", int), number("the freedom index", int)
        keyword("ORIGIN")
        line = toks[pos - 1][1]
        origin = number("ORIGIN seconds")
        keyword("FROM")
        start = number("FROM seconds")
        keyword("TO")
        end = number("TO seconds")
        if not start <= origin <= end or start >= end:
            raise FormatError(path, f"line {line}", f"FROM < TO with ORIGIN inside, got {origin} {start} {end}")
        keyword("ORDER")
        order = number("the order", int)
        if not 0 <= order <= 10:
            raise FormatError(path, f"line {toks[pos - 1][1]}", f"an order from 0 to 10, got {order}")
        keyword("COEFFICIENTS")
        coeffs = np.array([number("a coefficient") for _ in range(order + 1)])
        keyword("ENDEXPANSION")
        expansions.append(Expansion(seg, dof, origin, start, end, order, coeffs))
    keyword("ENDMOTION")
    if pos != len(toks):
        raise FormatError(path, f"line {toks[pos][1]}", f"ENDMOTION last; {toks[pos][0]!r} follows "
                                                        f"(EXPANSIONS says {count})")
    return name, figure, expansions


def dumps(name, figure, expansions):
    """Motion file text (what :func:`write` writes).

    Parameters
    ----------
    name, figure : str
        The motion's and the figure's names.
    expansions : list of Expansion

    Returns
    -------
    str
    """
    out = [f"MOTION {name}", f"FIGURE {figure}", f"EXPANSIONS {len(expansions)}"]
    for e in expansions:
        out += [f"EXPANSION {e.segment} {e.dof}",
                f"  ORIGIN {e.origin!r} FROM {e.start!r} TO {e.end!r}",
                f"  ORDER {e.order}",
                "  COEFFICIENTS " + " ".join(repr(float(c)) for c in e.coefficients),
                "ENDEXPANSION"]
    out.append("ENDMOTION")
    return "\n".join(out) + "\n"


def write(path, name, figure, expansions):
    """Write a motion file atomically.

    Parameters
    ----------
    path : str or Path
    name : str
        The motion's name.
    figure : str
        The figure's name.
    expansions : list of Expansion

    Raises
    ------
    WriteError
        When the file cannot be written (an old file of that name is kept).
    """
    write_text(path, dumps(name, figure, expansions))


def check_against(expansions, figure, path="motion"):
    """Check expansions against a figure.

    Parameters
    ----------
    expansions : list of Expansion
    figure : Figure
    path : str
        Named in messages.

    Returns
    -------
    None

    Raises
    ------
    CoreError
        When an expansion names a segment or freedom the figure lacks.
    """
    for e in expansions:
        if not 0 <= e.segment < len(figure.segments):
            raise CoreError(f"{path}: expansion for segment {e.segment}; figure {figure.name!r} has "
                            f"{len(figure.segments)} segments")
        joint = figure.segments[e.segment].joint
        n = len(joint.rotations) if joint is not None else 0
        if not 0 <= e.dof < n:
            raise CoreError(f"{path}: segment {figure.segments[e.segment].name!r} has {n} rotational "
                            f"freedoms; the expansion names freedom {e.dof}")


def write_angles_csv(path, times, columns, table):
    """Write a joint-angle table as CSV: 'time' (s), then one column per freedom (degrees); NaN
    cells are left empty.

    Parameters
    ----------
    path : str or Path
    times : (F,) array_like
        Seconds.
    columns : sequence of str
    table : (F, C) array_like
        Degrees.

    Raises
    ------
    WriteError
        When the file cannot be written (an old file of that name is kept).
    """
    lines = [",".join(["time", *columns])]
    for t, row in zip(times, table):
        cells = ["" if not np.isfinite(x) else f"{x:.6f}" for x in row]
        lines.append(",".join([f"{t:.6f}", *cells]))
    write_text(path, "\n".join(lines) + "\n")


def read_angles_csv(path):
    """Read a joint-angle CSV.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    (ndarray, list of str, ndarray)
        times (F,) seconds, the column names, the table (F, C) degrees with NaN for empty cells.

    Raises
    ------
    FormatError
        Naming the file and line: no 'time' header, a row of another width, a cell that is not a
        number.
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    if not lines or not lines[0].startswith("time"):
        raise FormatError(path, "line 1", "a header starting with 'time'")
    columns = lines[0].split(",")[1:]
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) != len(columns) + 1:
            raise FormatError(path, f"line {n}", f"{len(columns) + 1} cells, got {len(cells)}")
        try:
            rows.append([float(c) if c else np.nan for c in cells])
        except ValueError:
            raise FormatError(path, f"line {n}", "numbers") from None
    table = np.array(rows).reshape(-1, len(columns) + 1)
    return table[:, 0], columns, table[:, 1:]
