"""Read and write C3D motion-capture files.

:func:`read` accepts Intel, DEC and MIPS files in float or scaled-integer storage and returns a
:class:`Capture` in metres with NaN for invalid samples. :func:`write` writes a valid C3D
(Intel float by default; the other layouts too, for round trips).
"""

import math
from pathlib import Path

import numpy as np

from .. import units as unitlib
from ..errors import CoreError, FormatError
from ..files import read_bytes
from ..model import points

# the capture types this format reads and writes (core.model.capture), re-exported
from ..model.capture import Capture as Capture
from ..model.capture import Event as Event
from ..model.capture import _all_finite
from . import c3d_params
from .atomic import write_bytes
from .binary import PROCESSOR_BYTES, PROCESSOR_CODES, Processor

BLOCK = 512
MAGIC = 0x50
EVENT_KEY = 12345
MAX_HEADER_EVENTS = 18
INT16_RANGE = 32000  # integer storage keeps |raw| below this, clear of the int16 limit


# ----------------------------------------------------------------------------------------- read


def _get(params, group, name, default=None):
    return params.get(group, {}).get(name, default)


def _chained(params, group, name):
    """NAME, NAME2, NAME3 ... concatenated (labels and per-channel arrays past 255 entries)."""
    parts, k = [], 1
    while True:
        value = _get(params, group, name if k == 1 else f"{name}{k}")
        if value is None:
            break
        if isinstance(value, str):
            parts.append(value)
        elif isinstance(value, tuple):
            parts.extend(value)
        else:
            parts.extend(np.ravel(value).tolist())
        k += 1
    return parts


def _first(value, default=None):
    """The first number of a parameter value (scalar or array), or ``default`` when it holds none."""
    if value is None or isinstance(value, (str, tuple)):
        return default
    flat = np.ravel(value)
    if flat.size == 0 or not np.isfinite(flat[0]):
        return default
    return flat[0].item()


def _number(params, group, name, default):
    return _first(_get(params, group, name), default)


def _as_uint16(value):
    value = int(_first(value, 0))
    return value + 65536 if value < 0 else value


def _as_long(pair):
    if isinstance(pair, (str, tuple)) or not np.isfinite(np.ravel(pair).astype(float)).all():
        return None
    words = [w + 65536 if w < 0 else w for w in np.ravel(pair).astype(np.int64)[:2]]
    return words[0] + 65536 * words[1] if len(words) == 2 else None


def _unique_labels(raw, count):
    labels, renamed, seen = [], [], set()
    for i in range(count):
        label = raw[i].strip() if i < len(raw) else ""
        new = label if label and label not in seen else f"{label or 'unnamed'}#{i}"
        if new != label:
            renamed.append(f"{label!r} -> {new!r}")
        seen.add(new)
        labels.append(new)
    return labels, renamed


def _frame_claims(params, hdr_first, hdr_last):
    claims, first = [], hdr_first
    if hdr_last >= hdr_first:
        claims.append(hdr_last - hdr_first + 1)
    frames = _get(params, "POINT", "FRAMES")
    if _first(frames) is not None:
        integer = np.asarray(frames).dtype.kind in "iu"
        claims.append(_as_uint16(frames) if integer else int(min(_first(frames), 2 ** 62)))
    long_frames = _first(_get(params, "POINT", "LONG_FRAMES"))
    if long_frames is not None:
        claims.append(int(min(max(long_frames, 0), 2 ** 62)))
    start = _get(params, "TRIAL", "ACTUAL_START_FIELD")
    end = _get(params, "TRIAL", "ACTUAL_END_FIELD")
    if start is not None and end is not None:
        s, e = _as_long(start), _as_long(end)
        if s and e and e >= s:
            claims.append(e - s + 1)
            first = s
    return [c for c in claims if c > 0], first


def _header_events(buf, proc):
    if int(np.frombuffer(buf, proc.int16, 1, 298)[0]) != EVENT_KEY:
        return []
    count = int(np.frombuffer(buf, proc.int16, 1, 300)[0])
    if not 0 <= count <= MAX_HEADER_EVENTS:
        return []
    times = proc.decode_floats(np.frombuffer(buf, proc.float_raw, count, 304))
    labels = [buf[396 + 4 * i:400 + 4 * i].decode("latin-1").strip(" \x00") for i in range(count)]
    return [Event(lbl, "", float(t)) for lbl, t in zip(labels, times)]


def _param_events(params):
    used = _get(params, "EVENT", "USED")
    times = _get(params, "EVENT", "TIMES")
    if _first(used) is None or times is None or isinstance(times, (str, tuple)) or np.size(times) % 2:
        return []
    times = np.asarray(times, dtype=np.float64).reshape(-1, 2)
    count = min(_as_uint16(used), len(times))
    labels = list(_chained(params, "EVENT", "LABELS")) + [""] * count
    contexts = list(_chained(params, "EVENT", "CONTEXTS")) + [""] * count
    return [Event(labels[i], contexts[i], float(60.0 * times[i, 0] + times[i, 1]))
            for i in range(count)]


def _unit_factor(path, params, positions_sample, override, warnings):
    if override:
        return unitlib.require(override), override
    stored = _get(params, "POINT", "UNITS")
    if isinstance(stored, tuple):
        stored = next((u for u in stored if u), None)
    if isinstance(stored, str) and unitlib.metres_per(stored):
        return unitlib.metres_per(stored), stored.strip().lower()
    finite = np.abs(positions_sample[np.isfinite(positions_sample)])
    if finite.size == 0:
        return unitlib.metres_per("mm"), str(stored or "mm")
    guess = unitlib.guess_from_magnitude(float(np.median(finite)))
    warnings.append(f"POINT:UNITS is {'missing' if stored is None else repr(stored)}; "
                    f"assumed {guess} from the size of the coordinates")
    return unitlib.metres_per(guess), f"{guess} (assumed)"


def _decode_block(block, proc, integer, words, unsigned=False):
    """(F, words) stored words -> float32 (float storage) or int32 (integer storage)."""
    if integer:
        dtype = proc.uint16 if unsigned else proc.int16
        return block.view(dtype).reshape(len(block), words).astype(np.int32)
    return proc.decode_floats(block.view(proc.float_raw).reshape(len(block), words))


def read(path, *, units=None, rate=None, rate_scale=1.0, zero_gaps=True):
    """Read a C3D file: Intel, DEC or MIPS, float or scaled-integer storage.

    Parameters
    ----------
    path : str or Path
    units : {None, 'mm', 'cm', 'm', 'in', 'ft'}
        Overrides POINT:UNITS, for files that state it wrongly.
    rate : float or None
        Overrides the point rate, Hz.
    rate_scale : float
        Multiplies the rate (2.0 for the "x2" fix).
    zero_gaps : bool
        A marker sample stored as exactly (0, 0, 0) is a gap (some writers store gaps so, with a
        valid residual); read as invalid, with a warning. Model outputs and quantities keep
        their zeros.

    Returns
    -------
    Capture
        Positions (F, M, 3) metres with NaN for invalid samples; garbage numbers in a file
        become NaN too.

    Raises
    ------
    FormatError
        Naming the file and byte offset (or parameter) and what was expected, for malformed
        input; nothing is allocated by an untrusted count before it is checked against the
        file's size.
    CoreError
        When the file cannot be read.
    """
    with np.errstate(invalid="ignore", over="ignore"):
        return _read(path, units=units, rate=rate, rate_scale=rate_scale, zero_gaps=zero_gaps)


def _read(path, *, units=None, rate=None, rate_scale=1.0, zero_gaps=True):
    """Read a C3D file.

    units: override POINT:UNITS ('mm', 'cm', 'm', 'in', 'ft'), for files that state it wrongly.
    rate: override the point rate (Hz); rate_scale: multiply the rate (2.0 for the "x2" fix).
    zero_gaps: a marker sample stored as exactly (0, 0, 0) is a gap (some writers store gaps so,
    with a valid residual word); it is read as invalid, with a warning. Model outputs and
    quantities (:mod:`core.model.points`) keep their zeros.
    Raises :class:`FormatError` naming the file and byte offset for malformed input.
    """
    path = Path(path)
    buf = read_bytes(path)
    if len(buf) < BLOCK:
        raise FormatError(path, "byte 0", f"a 512-byte C3D header; the file has {len(buf)} bytes")
    if buf[1] != MAGIC:
        raise FormatError(path, "byte 1", f"the C3D key 0x50 (80), got {buf[1]}")
    param_block = buf[0]
    pstart = (param_block - 1) * BLOCK
    if param_block < 2 or pstart + 4 > len(buf):
        raise FormatError(path, "byte 0", f"a parameter block number from 2 to {len(buf) // BLOCK}, "
                                          f"got {param_block}")
    code = buf[pstart + 3]
    if code not in PROCESSOR_CODES:
        raise FormatError(path, f"byte {pstart + 3}",
                          f"processor type 84 (Intel), 85 (DEC) or 86 (MIPS), got {code}")
    proc = Processor(PROCESSOR_CODES[code])
    hdr = np.frombuffer(buf, proc.int16, 12, 0).astype(np.int64)
    hdr_u = np.where(hdr < 0, hdr + 65536, hdr)
    hdr_scale = float(proc.decode_floats(np.frombuffer(buf, proc.float_raw, 1, 12))[0])
    hdr_rate = float(proc.decode_floats(np.frombuffer(buf, proc.float_raw, 1, 20))[0])
    params, warnings = c3d_params.parse(path, buf, pstart, proc)
    warnings = list(warnings)

    n_markers = int(hdr_u[1])
    used = _get(params, "POINT", "USED")
    if _first(used) is not None:
        if _as_uint16(used) != n_markers:
            warnings.append(f"POINT:USED is {_as_uint16(used)} but the header says {n_markers} points; "
                            "using POINT:USED")
        n_markers = _as_uint16(used)
    analog_words = int(hdr_u[2])
    scale = float(_number(params, "POINT", "SCALE", hdr_scale))
    if not math.isfinite(scale):
        raise FormatError(path, "POINT:SCALE", f"a finite scale factor, got {scale}")
    integer = scale > 0
    word = 2 if integer else 4
    frame_bytes = word * (4 * n_markers + analog_words)

    data_block = int(hdr_u[8])
    ds = _get(params, "POINT", "DATA_START")
    if _first(ds) is not None and _as_uint16(ds) != data_block and _as_uint16(ds) > param_block:
        warnings.append(f"POINT:DATA_START is block {_as_uint16(ds)}, the header says {data_block}; "
                        "using POINT:DATA_START")
        data_block = _as_uint16(ds)
    dstart = (data_block - 1) * BLOCK

    claims, first_frame = _frame_claims(params, int(hdr_u[3]), int(hdr_u[4]))
    if first_frame < 1:
        warnings.append(f"the first frame number is {first_frame}; C3D numbers frames from 1, taken as 1")
        first_frame = 1
    if frame_bytes and dstart >= len(buf) and (max(claims, default=0) > 0):
        raise FormatError(path, "header word 9 / POINT:DATA_START",
                          f"a data block inside the file; block {data_block} starts at byte {dstart}, "
                          f"the file has {len(buf)} bytes")
    available = (len(buf) - dstart) // frame_bytes if frame_bytes and dstart < len(buf) else 0
    claimed = max(claims) if claims else available
    if frame_bytes and claimed and not available:
        raise FormatError(path, f"byte {dstart}",
                          f"frames of {frame_bytes} bytes from the data block on; the file claims "
                          f"{claimed} frames but ends at byte {len(buf)} before the first is complete")
    n_frames = min(claimed, available) if frame_bytes else claimed
    if frame_bytes and available < claimed:
        warnings.append(f"the file claims {claimed} frames but holds {available}; read {available}")

    file_rate = float(_number(params, "POINT", "RATE", hdr_rate))
    point_rate = (file_rate if rate is None else float(rate)) * float(rate_scale)
    if not (math.isfinite(point_rate) and point_rate > 0):
        raise FormatError(path, "POINT:RATE", f"a positive frame rate, got {point_rate} "
                                              "(give a rate override)")

    if n_frames * frame_bytes:
        block = np.frombuffer(buf, np.uint8, n_frames * frame_bytes, dstart).reshape(n_frames, frame_bytes)
    else:
        block = np.zeros((n_frames, frame_bytes), np.uint8)
    pw = 4 * n_markers * word
    pts = _decode_block(block[:, :pw], proc, integer, 4 * n_markers).reshape(n_frames, n_markers, 4)

    stride = max(1, n_frames // 200)
    factor, source_units = _unit_factor(path, params, pts[::stride, :, :3].astype(np.float64),
                                        units, warnings)
    coord_scale = scale * factor if integer else factor
    positions = np.empty((n_frames, n_markers, 3))
    for k in range(3):      # a coordinate at a time: strided casts of all three run three times slower
        np.multiply(pts[..., k], coord_scale, out=positions[..., k])
    last = pts[..., 3]
    if integer:
        invalid, iw = last < 0, last
    else:
        invalid = ~(last >= 0)
        with np.errstate(invalid="ignore"):  # NaN words are invalid samples, masked below
            iw = last.astype(np.int32)
    del pts
    invalid |= ~np.isfinite(positions[..., 0] + positions[..., 1] + positions[..., 2])
    low = np.bitwise_and(iw, 0xFF)
    residuals = np.multiply(low, abs(scale) * factor, dtype=np.float64)
    np.right_shift(iw, 8, out=low)
    np.bitwise_and(low, 0xFF, out=low)
    cameras = low.astype(np.uint8)
    if invalid.any():
        positions[invalid] = np.nan
        residuals[invalid] = np.nan
        cameras[invalid] = 0

    raw_labels = [str(s) for s in _chained(params, "POINT", "LABELS")]
    labels, renamed = _unique_labels(raw_labels, n_markers)
    if renamed:
        warnings.append("labels renamed to be unique and non-empty: " + ", ".join(renamed))

    if zero_gaps and n_markers:
        is_marker = np.array([k == points.MARKER for k in points.kinds(labels, params)])
        zero = (positions[..., 0] == 0) & (positions[..., 1] == 0) & (positions[..., 2] == 0) & is_marker
        zero &= ~invalid
        if zero.any():
            positions[zero] = np.nan
            residuals[zero] = np.nan
            cameras[zero] = 0
            warnings.append(f"{int(zero.sum())} marker samples stored as (0, 0, 0) read as gaps")

    rate_factor = point_rate / file_rate if file_rate > 0 else 1.0
    analog, alabels, aunits, arate = _read_analog(params, block[:, pw:], proc, integer, analog_words,
                                                  hdr_u, point_rate, rate_factor, warnings)
    events = _param_events(params) or _header_events(buf, proc)
    return Capture(labels=tuple(labels), positions=positions, residuals=residuals,
                   camera_masks=cameras, rate=point_rate, first_frame=int(first_frame),
                   source_units=source_units, analog=analog, analog_labels=alabels,
                   analog_units=aunits, analog_rate=arate, events=tuple(events),
                   processor=proc.name, parameters=params, warnings=tuple(warnings),
                   source=str(path))


def _per_channel(params, name, channels, default, warnings):
    try:
        values = np.asarray(_chained(params, "ANALOG", name), dtype=np.float64)
    except (TypeError, ValueError):
        warnings.append(f"ANALOG:{name} is not numeric; taken as {default}")
        values = np.zeros(0)
    if len(values) < channels:
        if len(values):
            warnings.append(f"ANALOG:{name} has {len(values)} entries for {channels} channels; "
                            f"the rest taken as {default}")
        values = np.concatenate([values, np.full(channels - len(values), default)])
    return values[:channels]


def _read_analog(params, block, proc, integer, words, hdr_u, point_rate, rate_factor, warnings):
    """Analog samples (F * per_frame, C) scaled to channel units, with labels, units, rate."""
    if words == 0:
        return np.zeros((0, 0)), (), (), 0.0
    used = _get(params, "ANALOG", "USED")
    channels = _as_uint16(used) if _first(used) is not None else words // max(int(hdr_u[9]), 1)
    if channels <= 0 or words % channels:
        warnings.append(f"{words} analog words per frame do not divide into {channels} channels; "
                        "analog data skipped")
        return np.zeros((0, 0)), (), (), 0.0
    per_frame = words // channels
    fmt = _get(params, "ANALOG", "FORMAT", "SIGNED")
    unsigned = isinstance(fmt, str) and fmt.strip().upper() == "UNSIGNED"
    raw = _decode_block(block, proc, integer, words, unsigned).reshape(-1, channels)
    offsets = _per_channel(params, "OFFSET", channels, 0.0, warnings)
    if unsigned:
        offsets = np.where(offsets < 0, offsets + 65536, offsets)
    scales = _per_channel(params, "SCALE", channels, 1.0, warnings)
    gen = float(_number(params, "ANALOG", "GEN_SCALE", 1.0))
    analog = (raw - offsets) * (scales * gen)
    labels, _ = _unique_labels([str(s) for s in _chained(params, "ANALOG", "LABELS")], channels)
    aunits = [str(s) for s in _chained(params, "ANALOG", "UNITS")][:channels]
    aunits += [""] * (channels - len(aunits))
    arate = _number(params, "ANALOG", "RATE", None)
    arate = point_rate * per_frame if arate is None or arate <= 0 else float(arate) * rate_factor
    return analog, tuple(labels), tuple(aunits), float(arate)


# ---------------------------------------------------------------------------------------- write


def _chunks(name, values, size=255):
    out = {}
    for k in range(0, max(len(values), 1), size):
        out[name if k == 0 else f"{name}{k // size + 1}"] = tuple(values[k:k + size])
    return out


def _check_text(values, what):
    for v in values:
        try:
            data = v.encode("latin-1")
        except UnicodeEncodeError:
            raise CoreError(f"{what} {v!r} cannot be stored in C3D (Latin-1 text only)") from None
        if len(data) > 255:
            raise CoreError(f"{what} {v!r} is longer than the 255 characters C3D allows")


def _int_scale(values, limit=INT16_RANGE):
    finite = np.abs(values[np.isfinite(values)])
    peak = float(finite.max()) if finite.size else 0.0
    return peak / limit if peak > 0 else 1.0


def write(path, capture, *, processor="intel", storage="float", units="mm",
          header_events=True, parameter_events=True, analog_format="signed",
          extra_parameters=None):
    """Write ``capture`` to ``path`` as C3D, atomically (a temporary file renamed into place).

    Parameters
    ----------
    path : str or Path
    capture : Capture
    processor : {'intel', 'dec', 'mips'}
    storage : {'float', 'integer'}
        'integer' is scaled 16-bit.
    units : {'mm', 'cm', 'm', 'in', 'ft'}
        The file's length unit.
    header_events, parameter_events : bool
        Events go to the EVENT group and, up to 18, to the header table.
    analog_format : {'signed', 'unsigned'}
        16-bit analog words (integer storage).
    extra_parameters : dict or None
        ``{GROUP: {NAME: value}}`` added to (or replacing) what is written.

    Raises
    ------
    CoreError
        For an option outside its choices, labels or texts C3D cannot hold, or values integer
        storage cannot scale.
    WriteError
        When the file cannot be written (an old file of that name is kept).
    """
    if processor not in PROCESSOR_BYTES:
        raise CoreError(f"processor must be one of {sorted(PROCESSOR_BYTES)}, got {processor!r}")
    if storage not in ("float", "integer"):
        raise CoreError(f"storage must be 'float' or 'integer', got {storage!r}")
    factor = unitlib.require(units)
    proc = Processor(processor)
    integer = storage == "integer"
    frames, markers = capture.n_frames, capture.n_markers
    if frames == 0:
        raise CoreError("a C3D file needs at least one frame")
    _check_text(capture.labels, "marker label")
    _check_text(capture.analog_labels, "analog label")
    _check_text([e.label for e in capture.events] + [e.context for e in capture.events], "event text")

    coords = capture.positions / factor
    valid = _all_finite(coords)
    res = np.where(valid, np.nan_to_num(capture.residuals / factor, nan=0.0), 0.0)
    if integer:
        point_scale = _int_scale(coords)
        res_scale = point_scale
    else:
        peak = float(res.max()) if res.size else 0.0
        res_scale = 0.1 if peak <= 25.5 else peak / 255.0
        point_scale = -res_scale
    res_byte = np.clip(np.rint(res / res_scale), 0, 255).astype(np.int64)
    cam = capture.camera_masks.astype(np.int64) & (0x7F if integer else 0xFF)
    fourth = np.where(valid, (cam << 8) | res_byte, -1)

    analog = capture.analog
    channels = analog.shape[1] if analog.size else 0
    per_frame = analog.shape[0] // frames if channels else 0
    if analog_format not in ("signed", "unsigned"):
        raise CoreError(f"analog_format must be 'signed' or 'unsigned', got {analog_format!r}")
    unsigned = integer and analog_format == "unsigned"
    a_offset = 32768 if unsigned else 0
    if integer:
        a_scales = np.array([_int_scale(analog[:, c]) for c in range(channels)])
    else:
        a_scales = np.ones(channels)

    words = 4 * markers + channels * per_frame
    table = np.zeros((frames, words), np.float64)
    pts = table[:, :4 * markers].reshape(frames, markers, 4)
    pts[..., :3] = np.where(valid[..., None], coords / (point_scale if integer else 1.0), 0.0)
    pts[..., 3] = fourth
    if channels:
        table[:, 4 * markers:] = (analog / a_scales + a_offset).reshape(frames, per_frame * channels)
    data = proc.encode_ints(np.rint(table).astype(np.int64)) if integer else proc.encode_floats(table)

    events = capture.events
    first = int(capture.first_frame)
    last = first + frames - 1
    params = {
        "POINT": {
            "USED": markers, "FRAMES": min(frames, 65535), "LONG_FRAMES": float(frames),
            "DATA_START": 0, "SCALE": float(point_scale), "RATE": float(capture.rate),
            "UNITS": units,
            **_chunks("LABELS", list(capture.labels)),
            "X_SCREEN": str(_get(capture.parameters, "POINT", "X_SCREEN", "+X")),
            "Y_SCREEN": str(_get(capture.parameters, "POINT", "Y_SCREEN", "+Z")),
        },
        "ANALOG": {
            "USED": channels,
            "RATE": float(capture.analog_rate or capture.rate * per_frame) if channels else 0.0,
            "GEN_SCALE": 1.0, "FORMAT": "UNSIGNED" if unsigned else "SIGNED",
            **_chunks("SCALE", [float(s) for s in a_scales]),
            **_chunks("OFFSET", [a_offset - 65536 if unsigned else 0] * channels),
            **_chunks("LABELS", list(capture.analog_labels)),
            **_chunks("UNITS", list(capture.analog_units)),
        },
        "TRIAL": {"ACTUAL_START_FIELD": np.array([first & 0xFFFF, first >> 16]),
                  "ACTUAL_END_FIELD": np.array([last & 0xFFFF, last >> 16])},
    }
    for name in ("SCALE", "OFFSET"):
        for key in [k for k in params["ANALOG"] if k.startswith(name)]:
            params["ANALOG"][key] = np.array(params["ANALOG"][key],
                                             dtype=np.int64 if name == "OFFSET" else np.float64)
    if parameter_events and events:
        params["EVENT"] = {
            "USED": len(events),
            **_chunks("LABELS", [e.label for e in events]),
            **_chunks("CONTEXTS", [e.context for e in events]),
            "TIMES": np.array([[e.time // 60.0, e.time - 60.0 * (e.time // 60.0)] for e in events]),
        }

    for group, members in (extra_parameters or {}).items():
        params.setdefault(group.upper(), {}).update({k.upper(): v for k, v in members.items()})
    body = c3d_params.encode(params, proc)
    n_pblocks = -(-(4 + len(body)) // BLOCK)
    data_block = 2 + n_pblocks
    params["POINT"]["DATA_START"] = data_block
    body = c3d_params.encode(params, proc)
    psection = bytes([1, MAGIC, n_pblocks, PROCESSOR_BYTES[processor]]) + body
    psection = psection.ljust(n_pblocks * BLOCK, b"\x00")

    header = bytearray(BLOCK)
    header[0], header[1] = 2, MAGIC
    ints = [markers, channels * per_frame, min(first, 65535), min(last, 65535), 10]
    header[2:12] = proc.encode_ints(ints)
    header[12:16] = proc.encode_floats([point_scale])
    header[16:20] = proc.encode_ints([data_block, per_frame])
    header[20:24] = proc.encode_floats([capture.rate])
    if header_events and events:
        shown = events[:MAX_HEADER_EVENTS]
        header[298:302] = proc.encode_ints([EVENT_KEY, len(shown)])
        header[304:304 + 4 * len(shown)] = proc.encode_floats([e.time for e in shown])
        header[376:376 + len(shown)] = bytes(len(shown))
        for i, e in enumerate(shown):
            header[396 + 4 * i:400 + 4 * i] = e.label.encode("latin-1")[:4].ljust(4)
    padded = len(data) + (-len(data)) % BLOCK
    write_bytes(path, bytes(header) + psection + data.ljust(padded, b"\x00"))
