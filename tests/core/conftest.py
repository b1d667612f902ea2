import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
SHARED = ROOT.parent / "shared" / "data"


def shared_or_skip(*parts):
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"{path} not found: the ../shared data folder is absent (a fresh clone)")
    return path


@pytest.fixture(scope="session")
def c3d_oracle():
    return json.loads(shared_or_skip("oracle_c3d.json").read_text())


@pytest.fixture(scope="session")
def figure():
    """The bundled figure, human16."""
    from core.formats import atm
    return atm.read(ROOT / "assets" / "human16.atm")


@pytest.fixture(scope="session")
def marker_set():
    """The bundled CMU 41-marker set."""
    from core.formats import markerset
    return markerset.read(ROOT / "assets" / "cmu41.txt")
