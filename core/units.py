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
    """Metres in one ``unit`` ('mm', 'cm', 'm', 'in', 'ft' or a spelled-out name), or None."""
    return METRES_PER_UNIT.get(str(unit).strip().lower())


def require(unit):
    """Like :func:`metres_per` but raises :class:`CoreError` for an unknown unit."""
    factor = metres_per(unit)
    if factor is None:
        raise CoreError(f"unknown length unit {unit!r}; expected one of {', '.join(CANONICAL)}")
    return factor


def guess_from_magnitude(median_abs):
    """Guess the unit of coordinates whose median absolute value is ``median_abs``.

    A human-scale capture spans about 0.1-10 m, so values past 20 are millimetres
    and values under 20 are metres.
    """
    return "mm" if median_abs > 20.0 else "m"
