"""The examples in core's docstrings run and give what they show."""

import doctest
import importlib

import pytest

MODULES = ["core.points", "core.markerset", "core.frames", "core.anatomy", "core.fit", "core.geometry",
           "core.retarget", "core.taylor"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0, result
