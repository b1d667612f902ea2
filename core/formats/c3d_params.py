"""The C3D parameter section: decode into ``{GROUP: {NAME: value}}`` and encode back.

Values: strings for 1-D character arrays, tuples of strings for 2-D ones, Python scalars for
0-D numbers, numpy arrays for numeric arrays. C3D lists dimensions first-fastest, so an array
stored with dimensions ``[d1, d2]`` has numpy shape ``(d2, d1)``: EVENT:TIMES ``[2, n]`` is
``(n, 2)``, one ``(minutes, seconds)`` row per event.
"""

import numpy as np

from ..errors import FormatError
from .binary import Processor

TYPE_CHAR, TYPE_BYTE, TYPE_INT, TYPE_FLOAT = -1, 1, 2, 4
MAX_DIMENSIONS = 7


class _Cursor:
    """Bounds-checked reads from the file buffer; every failure names the byte offset."""

    def __init__(self, path, buf, proc):
        self.path, self.buf, self.proc = path, buf, proc

    def need(self, pos, size, what):
        if pos < 0 or pos + size > len(self.buf):
            raise FormatError(self.path, f"byte {pos}",
                              f"{what} needs {size} bytes but the file ends at byte {len(self.buf)}")

    def u8(self, pos, what):
        self.need(pos, 1, what)
        return self.buf[pos]

    def i8(self, pos, what):
        v = self.u8(pos, what)
        return v - 256 if v > 127 else v

    def i16(self, pos, what):
        self.need(pos, 2, what)
        return int(np.frombuffer(self.buf, self.proc.int16, 1, pos)[0])


def _decode_value(cur, pos, ptype, dims, what):
    count = int(np.prod(dims)) if dims else 1
    size = abs(ptype) * count
    cur.need(pos, size, what)
    data = cur.buf[pos:pos + size]
    if ptype == TYPE_CHAR:
        text = data.decode("latin-1")
        if len(dims) <= 1:
            return text.strip(" \x00")
        width, rows = dims[0], int(np.prod(dims[1:]))
        return tuple(text[i * width:(i + 1) * width].strip(" \x00") for i in range(rows))
    if ptype == TYPE_BYTE:
        arr = np.frombuffer(data, np.int8).astype(np.int32)
    elif ptype == TYPE_INT:
        arr = cur.proc.decode_ints(data)
    else:
        arr = cur.proc.decode_floats(np.frombuffer(data, cur.proc.float_raw)).astype(np.float64)
    if not dims:
        return arr[0].item()
    return arr.reshape(tuple(reversed(dims)))


def parse(path, buf, start, proc: Processor):
    """Parse the parameter section beginning at byte ``start`` (its 4-byte header): records are
    followed by their forward offsets up to the end of the section's declared blocks.

    Parameters
    ----------
    path : str or Path
        Named in messages.
    buf : bytes
        The whole file.
    start : int
        Byte offset of the section.
    proc : Processor
        The file's byte layout.

    Returns
    -------
    (dict, list of str)
        ``{GROUP: {NAME: value}}`` and warnings.

    Raises
    ------
    FormatError
        Naming the file and byte: a record past the section, an offset that does not move forward
        (instead of a loop), a dimension the bytes cannot hold.
    """
    cur = _Cursor(path, buf, proc)
    groups, raw_params, warnings = {}, [], []
    blocks = cur.u8(start + 2, "parameter block count")
    end = min(len(buf), start + 512 * blocks) if blocks else len(buf)
    pos = start + 4
    while pos < end:
        nlen = cur.i8(pos, "parameter name length")
        if nlen == 0:
            break
        gid = cur.i8(pos + 1, "parameter group id")
        name_len = abs(nlen)
        cur.need(pos + 2, name_len, "parameter name")
        name = buf[pos + 2:pos + 2 + name_len].decode("latin-1").strip().upper()
        off_pos = pos + 2 + name_len
        offset = cur.i16(off_pos, f"offset field of {name!r}")
        if offset < 0:
            raise FormatError(path, f"byte {off_pos}",
                              f"a forward offset to the record after {name!r}, got {offset} "
                              "(the parameter chain would loop)")
        if 0 < offset < 3:
            raise FormatError(path, f"byte {off_pos}",
                              f"an offset of at least 3 past the record {name!r}, got {offset}")
        nxt = off_pos + offset if offset else None
        if gid < 0:
            groups[-gid] = name
        elif gid > 0:
            ptype = cur.i8(off_pos + 2, f"type of {name!r}")
            ndim = cur.u8(off_pos + 3, f"dimension count of {name!r}")
            cur.need(off_pos + 4, ndim, f"dimensions of {name!r}")
            dims = list(buf[off_pos + 4:off_pos + 4 + ndim])
            if ptype not in (TYPE_CHAR, TYPE_BYTE, TYPE_INT, TYPE_FLOAT):
                warnings.append(f"parameter {name!r} at byte {pos} has unknown type {ptype}; skipped")
            elif ndim > MAX_DIMENSIONS:
                warnings.append(f"parameter {name!r} at byte {pos} has {ndim} dimensions (C3D allows "
                                f"{MAX_DIMENSIONS}); skipped")
            else:
                value = _decode_value(cur, off_pos + 4 + ndim, ptype, dims, f"value of {name!r}")
                raw_params.append((gid, name, value, pos))
        if nxt is None:
            break
        pos = nxt
    params = {g: {} for g in groups.values()}
    for gid, name, value, at in raw_params:
        group = groups.get(gid)
        if group is None:
            warnings.append(f"parameter {name!r} at byte {at} names group id {gid}, which is not defined")
            group = f"GROUP{gid}"
            params.setdefault(group, {})
        params[group][name] = value
    return params, warnings


def _record_head(name, gid):
    name_b = name.encode("ascii")
    return bytes([len(name_b), gid & 0xFF]) + name_b


def _param_body(value, proc):
    if isinstance(value, str):
        data = value.encode("latin-1")
        return bytes([TYPE_CHAR & 0xFF, 1, len(data)]) + data
    if isinstance(value, (tuple, list)) and all(isinstance(v, str) for v in value):
        width = max([len(v.encode("latin-1")) for v in value] + [1])
        data = b"".join(v.encode("latin-1").ljust(width) for v in value)
        return bytes([TYPE_CHAR & 0xFF, 2, width, len(value)]) + data
    arr = np.asarray(value)
    dims = tuple(reversed(arr.shape))
    head = bytes([len(dims)]) + bytes(dims)
    if arr.dtype.kind in "iub":
        return bytes([TYPE_INT]) + head + proc.encode_ints(arr.ravel())
    return bytes([TYPE_FLOAT]) + head + proc.encode_floats(arr.ravel())


def encode(params, proc: Processor):
    """Parameter records (without the 4-byte header): integer values as 16-bit integers (type 2),
    other numbers as floats (type 4), str and tuples of str as character arrays; the last record's
    offset is 0, which ends the chain.

    Parameters
    ----------
    params : dict
        ``{GROUP: {NAME: value}}``.
    proc : Processor

    Returns
    -------
    bytes

    Raises
    ------
    CoreError
        For names or values C3D cannot hold.
    """
    records = []
    for gid, (group, members) in enumerate(params.items(), start=1):
        records.append((_record_head(group, -gid), b"\x00"))
        for name, value in members.items():
            records.append((_record_head(name, gid), _param_body(value, proc) + b"\x00"))
    out = bytearray()
    for i, (head, body) in enumerate(records):
        offset = 0 if i == len(records) - 1 else 2 + len(body)
        out += head + proc.encode_ints([offset]) + body
    return bytes(out)
