"""The examples in core's docstrings run and give what they show: every core module whose source
holds an example is found and run."""

import doctest
import importlib
from pathlib import Path

import pytest

CORE = Path(__file__).resolve().parents[2] / "core"
MODULES = sorted(".".join(("core", *p.relative_to(CORE).with_suffix("").parts)) for p in CORE.rglob("*.py")
                 if ">>> " in p.read_text() and p.name != "__main__.py")


def test_the_examples_are_found():
    assert {"core.model.markerset", "core.maths.fit", "core.maths.taylor", "core.maths.retarget"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0, result
