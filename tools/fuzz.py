"""Long fuzzing run: ``.venv/core/bin/python tools/fuzz.py --seconds 600 [--seed N]``.

Prints the inputs tried and each distinct failure (the input is saved under --keep)."""

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "core"))
import fuzzing  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--seconds", type=float, default=600)
parser.add_argument("--seed", type=int, default=0)
parser.add_argument("--keep", default="out/fuzz", help="folder for failing inputs")
args = parser.parse_args()
with tempfile.TemporaryDirectory() as tmp:
    tried, failures = fuzzing.run(tmp, budget_seconds=args.seconds, seed=args.seed)
print(f"inputs tried: {tried}")
print(f"distinct failures: {len(failures)}")
keep = Path(args.keep)
for k, (problem, data) in enumerate(failures.values()):
    keep.mkdir(parents=True, exist_ok=True)
    (keep / f"failure_{k}.bin").write_bytes(data)
    print(f"  {problem}  -> {keep / f'failure_{k}.bin'}")
sys.exit(1 if failures else 0)
