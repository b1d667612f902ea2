"""The public API's docstrings carry numpydoc sections: what goes in (shapes, units), what comes
out, what is raised; result types list their attributes."""

import inspect
from pathlib import Path

import pytest

from core.formats import atm, c3d, correlation, markerset, medit, motion, ply
from core.maths import fit, retarget, skeleton, taylor
from core.model import figure
from core.model import markerset as markers

CORE = Path(__file__).resolve().parents[2] / "core"
COMPLETE = sorted(".".join(("core", *p.relative_to(CORE).with_suffix("").parts)) for p in CORE.rglob("*.py")
                  if p.name not in ("__init__.py", "__main__.py"))

FUNCTIONS = {
    fit.fit_joint: ("Parameters", "Returns", "Raises", "Examples"),
    fit.fit_sphere: ("Parameters", "Returns", "Raises", "Examples"),
    skeleton.solve: ("Parameters", "Returns", "Raises"),
    taylor.fit_window: ("Parameters", "Returns", "Raises", "Examples"),
    taylor.windows: ("Parameters", "Returns", "Raises"),
    c3d.read: ("Parameters", "Returns", "Raises"),
    c3d.write: ("Parameters", "Raises"),
    atm.read: ("Parameters", "Returns", "Raises"),
    atm.write: ("Raises",),
    markerset.read: ("Parameters", "Returns", "Raises"),
    markerset.detect: ("Raises",),
    medit.read: ("Parameters", "Returns", "Raises"),
    motion.read: ("Returns", "Raises"),
    motion.write: ("Raises",),
    correlation.read: ("Parameters", "Returns", "Raises"),
    ply.read: ("Returns", "Raises"),
    retarget.calibration_rotations: ("Raises",),
}
TYPES = [fit.SphereFit, fit.JointFit, taylor.WindowReport, figure.Figure, figure.Segment, markers.Marker,
         markers.MarkerSet, retarget.Rest, retarget.Scale]


@pytest.mark.parametrize("function", FUNCTIONS, ids=lambda f: f"{f.__module__}.{f.__name__}")
def test_public_functions_say_what_goes_in_and_out(function):
    doc = inspect.getdoc(function)
    missing = [s for s in FUNCTIONS[function] if f"{s}\n{'-' * len(s)}" not in doc]
    assert missing == []


def _attributes(doc):
    """Names listed in a numpydoc Attributes section ('a, b : type' lines)."""
    section = doc.split("Attributes\n----------\n", 1)[1].split("\n\n")[0]
    names = set()
    for line in section.splitlines():
        if line and not line.startswith(" "):
            names.update(n.strip() for n in line.split(" :")[0].split(","))
    return names


def _dataclasses():
    import dataclasses
    import importlib
    found = []
    for name in COMPLETE:
        module = importlib.import_module(name)
        found += [k for n, k in vars(module).items() if inspect.isclass(k) and dataclasses.is_dataclass(k)
                  and k.__module__ == name and not n.startswith("_")]
    return found


@pytest.mark.parametrize("kind", sorted(set(TYPES) | set(_dataclasses()), key=lambda t: t.__qualname__),
                         ids=lambda t: t.__name__)
def test_result_types_list_every_field(kind):
    doc = inspect.getdoc(kind)
    assert "Attributes\n----------" in doc
    fields = list(kind.__dataclass_fields__)
    assert [f for f in fields if f not in _attributes(doc)] == []


@pytest.mark.parametrize("name", COMPLETE)
def test_every_public_function_of_these_modules_is_documented(name):
    import importlib
    module = importlib.import_module(name)
    public = [f for n, f in vars(module).items() if inspect.isfunction(f) and not n.startswith("_")
              and f.__module__ == name]
    def has(f, section):
        return f"{section}\n{'-' * len(section)}" in (inspect.getdoc(f) or "")
    # a writer returns nothing: it says what it raises instead
    undocumented = [f.__name__ for f in public
                    if not (has(f, "Parameters") and (has(f, "Returns") or has(f, "Raises")))]
    assert undocumented == []


def test_the_readme_names_still_import():
    """``from core import c3d, atm, markerset, skeleton, fit`` (the README's example) gives the
    modules where they live now."""
    import core
    from core.formats import atm as atm_module
    from core.maths import fit as fit_module
    assert (core.c3d, core.atm, core.markerset, core.skeleton, core.fit) == (
        c3d, atm_module, markerset, skeleton, fit_module)
