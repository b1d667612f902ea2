"""Length units of capture files, in metres."""

from .errors import CoreError

METRES_PER_UNIT = {
    "mm": 1e-3, "millimeter": 1e-3, "millimeters": 1e-3, "millimetre": 1e-3, "millimetres": 1e-3,
    "cm": 1e-2, "centimeter": 1e-2, "centimeters": 1e-2, "centimetre": 1e-2, "centimetres": 1e-2,
    "m": 1.0, "meter": 1.0, "meters": 1.0, "metre": 1.0, "metres": 1.0,
    "in": 0.0254, "inch": 0.0254, "inches": 0.0254,
    "ft": 0.3048, "foot": 0.3048, "feet": 0.3048,
}

CANONICAL = ("mm", "cm", "m", "in", "ft")


def metres_per(unit):
    """Metres in one unit.

    Parameters
    ----------
    unit : str
        'mm', 'cm', 'm', 'in', 'ft' or a spelled-out name.

    Returns
    -------
    float or None
        None for an unknown unit.

    Examples
    --------
    >>> metres_per("mm"), metres_per("furlong")
    (0.001, None)
    """
    return METRES_PER_UNIT.get(str(unit).strip().lower())


def require(unit):
    """Metres in one unit, which must be known.

    Parameters
    ----------
    unit : str

    Returns
    -------
    float

    Raises
    ------
    CoreError
        For an unknown unit.
    """
    factor = metres_per(unit)
    if factor is None:
        raise CoreError(f"unknown length unit {unit!r}; expected one of {', '.join(CANONICAL)}")
    return factor


def guess_from_magnitude(median_abs):
    """The unit of coordinates judged by their size: a human-scale capture spans about 0.1-10 m, so
    values past 20 are millimetres and values under 20 are metres.

    Parameters
    ----------
    median_abs : float
        Median absolute coordinate.

    Returns
    -------
    {'mm', 'm'}
    """
    return "mm" if median_abs > 20.0 else "m"
