"""Mutation fuzzing of every reader: real files and the project's own fixtures, mutated.

Every input must end in success or a CoreError naming the file, without a numpy RuntimeWarning
on the way (a user's terminal shows those); peak traced memory stays within a small multiple of
the input, and time within a second per megabyte. ``tools/fuzz.py`` runs it
for as long as asked; the test suite runs a short deterministic slice.
"""

import re
import struct
import sys
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
SHARED = ROOT.parent / "shared" / "data"

from core.formats import atm, c3d, correlation, markerset, medit, motion, ply  # noqa: E402

try:  # imported up front so that its import is not counted as a reader's memory
    import trimesh.exchange.ply  # noqa: F401
except ImportError:
    trimesh = None
from core.errors import CoreError  # noqa: E402

MEMORY_FACTOR = 12          # peak traced bytes per input byte ...
MEMORY_SLACK = 4 << 20      # ... plus this for small inputs (parameter dicts, arrays of labels)
SECONDS_PER_MB = 1.0
TIME_SLACK = 0.25           # seconds: interpreter noise on tiny inputs


def _c3d_seed(tmp):
    from core.synthetic import synth
    cap, _ = synth.rotating_segment(frames=60, n_markers=5)
    out = []
    for proc, storage in (("intel", "float"), ("dec", "integer"), ("mips", "float")):
        p = tmp / f"seed_{proc}_{storage}.c3d"
        c3d.write(p, cap, processor=proc, storage=storage)
        out.append(p)
    return out


def seeds(tmp):
    """{reader name: [seed file paths]}: the shared data where present, plus our own fixtures."""
    from core.synthetic import humanoid
    humanoid.write_assets(tmp / "assets")
    shared = {
        "c3d": sorted((SHARED / "c3d").glob("*.c3d"))[:12] if (SHARED / "c3d").is_dir() else [],
        "medit": sorted((SHARED / "mesh").glob("*.mesh*")) if (SHARED / "mesh").is_dir() else [],
        "ply": sorted((SHARED / "ply").glob("*.ply")) if (SHARED / "ply").is_dir() else [],
    }
    shared["medit"] = [p for p in shared["medit"] if p.stat().st_size < 500_000]
    corr = tmp / "seed_corr.txt"
    corr.write_text("3 WANDS\nMARKERSET cmu41.txt\nJim:LFWT = LFWT left\nJim:X = unknown\nJim:RKNE = RKNE\n")
    mot = tmp / "seed_motion.txt"
    mot.write_text("MOTION m\nFIGURE human16\nEXPANSIONS 1\nEXPANSION 5 0\n  ORIGIN 1.25 FROM 1.0 TO 1.5\n"
                   "  ORDER 3\n  COEFFICIENTS 12 35.1 -80.2 140\nENDEXPANSION\nENDMOTION\n")
    return {
        "c3d": shared["c3d"] + _c3d_seed(tmp),
        "medit": shared["medit"] + [tmp / "assets" / "leftshin.mesh"],
        "atm": [tmp / "assets" / "human16.atm"],
        "markerset": [tmp / "assets" / "cmu41.txt"],
        "correlation": [corr],
        "motion": [mot],
        "ply": shared["ply"],
    }


READERS = {
    "c3d": c3d.read,
    "medit": medit.read,
    "atm": atm.read,
    "markerset": markerset.read,
    "correlation": correlation.read,
    "motion": motion.read,
    "ply": ply.read,
}

NUMBER = re.compile(rb"-?\d+(\.\d+)?")
EXTREMES = [b"0", b"-1", b"-2147483648", b"4294967296", b"99999999999999", b"1e308", b"nan", b"inf", b"-inf",
            b"3"]


def mutate(data, rng, reader):
    """One mutated copy of ``data`` (bytes)."""
    data = bytearray(data)
    kind = rng.integers(0, 7)
    if kind == 0 and data:                                   # bit flips
        for _ in range(int(rng.integers(1, 9))):
            i = int(rng.integers(0, len(data)))
            data[i] ^= 1 << int(rng.integers(0, 8))
    elif kind == 1:                                          # truncation, at block boundaries too
        cut = int(rng.integers(0, len(data) + 1))
        if reader == "c3d" and rng.random() < 0.5:
            cut = (cut // 512) * 512 + int(rng.integers(-1, 2))
        data = data[:max(cut, 0)]
    elif kind == 2 and reader in ("c3d", "medit") and len(data) > 8:   # binary counts set to extremes
        for _ in range(int(rng.integers(1, 4))):
            i = int(rng.integers(0, len(data) - 4)) & ~1
            data[i:i + 4] = struct.pack("<i", int(rng.choice([0, -1, 65535, 32767, -32768, 2 ** 31 - 1, 7])))
    elif kind == 3:                                          # numbers in text replaced by extremes
        matches = list(NUMBER.finditer(bytes(data)))
        if matches:
            for _ in range(int(rng.integers(1, 4))):
                m = matches[int(rng.integers(0, len(matches)))]
                data[m.start():m.end()] = bytes(rng.choice(EXTREMES))
                matches = list(NUMBER.finditer(bytes(data)))
                if not matches:
                    break
    elif kind == 4:                                          # non-UTF-8 bytes
        i = int(rng.integers(0, len(data) + 1))
        data[i:i] = bytes(rng.integers(128, 256, int(rng.integers(1, 8))).astype(np.uint8))
    elif kind == 5 and data:                                 # duplicate or drop a line / block
        lines = bytes(data).split(b"\n")
        i = int(rng.integers(0, len(lines)))
        if rng.random() < 0.5:
            lines.insert(i, lines[i])
        else:
            lines.pop(i)
        data = bytearray(b"\n".join(lines))
    elif reader == "atm":                                    # parent chains that loop
        text = bytes(data)
        parents = list(re.finditer(rb"PARENT (-?\d+)", text))
        if parents:
            m = parents[int(rng.integers(0, len(parents)))]
            data[m.start(1):m.end(1)] = str(int(rng.integers(-1, 20))).encode()
    return bytes(data)


def check_one(reader, path, data, tmp):
    """Run one input; returns None when it behaved, else a string describing the failure."""
    target = tmp / f"fuzz_input{Path(path).suffix}"
    target.write_bytes(data)
    if reader == "atm":                                      # keep the meshes beside it
        for mesh in Path(path).parent.glob("*.mesh"):
            dest = tmp / mesh.name
            if not dest.exists():
                dest.write_bytes(mesh.read_bytes())
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            READERS[reader](target)
    except CoreError as exc:
        if target.name not in str(exc) and str(target) not in str(exc):
            return f"{reader}: CoreError without the file name: {exc}"
    except RecursionError as exc:
        return f"{reader}: {type(exc).__name__}: {exc}"
    except Exception as exc:  # the point of fuzzing: any other exception is a bug to report
        return f"{reader}: {type(exc).__name__}: {str(exc)[:200]}"
    finally:
        elapsed = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    if peak > MEMORY_FACTOR * len(data) + MEMORY_SLACK:
        return f"{reader}: peak memory {peak} bytes for a {len(data)}-byte input"
    if elapsed > SECONDS_PER_MB * len(data) / 1e6 + TIME_SLACK:
        return f"{reader}: {elapsed:.2f} s for a {len(data)}-byte input"
    return None


def run(tmp, budget_inputs=None, budget_seconds=None, seed=0, readers=None):
    """Fuzz until either budget is spent; returns (inputs tried, {failure: example input})."""
    tmp = Path(tmp)
    rng = np.random.default_rng(seed)
    pools = {k: v for k, v in seeds(tmp).items() if v and (readers is None or k in readers)}
    if trimesh is None:
        pools.pop("ply", None)
    originals = {k: [(p, p.read_bytes()) for p in v] for k, v in pools.items()}
    failures, tried, start = {}, 0, time.perf_counter()
    names = sorted(originals)
    while True:
        if budget_inputs is not None and tried >= budget_inputs:
            break
        if budget_seconds is not None and time.perf_counter() - start > budget_seconds:
            break
        reader = names[tried % len(names)]
        path, data = originals[reader][int(rng.integers(0, len(originals[reader])))]
        mutated = mutate(data, rng, reader)
        problem = check_one(reader, path, mutated, tmp)
        tried += 1
        if problem is not None:
            key = re.sub(r"\d+", "N", problem)[:160]
            failures.setdefault(key, (problem, mutated))
    return tried, failures
