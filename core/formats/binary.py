"""Numbers as the three C3D processor types store them.

84 Intel: little-endian integers, IEEE floats.
85 DEC: little-endian integers, VAX F-floats (IEEE with the 16-bit halves swapped, times 4).
86 MIPS/SGI: big-endian integers and IEEE floats.
"""

from dataclasses import dataclass

import numpy as np

PROCESSOR_CODES = {84: "intel", 85: "dec", 86: "mips"}
PROCESSOR_BYTES = {name: code for code, name in PROCESSOR_CODES.items()}


@dataclass(frozen=True)
class Processor:
    """Integer and float layout of one C3D processor type.

    Attributes
    ----------
    name : {'intel', 'dec', 'mips'}
    """

    name: str

    @property
    def order(self):
        return ">" if self.name == "mips" else "<"

    @property
    def int16(self):
        return np.dtype(self.order + "i2")

    @property
    def uint16(self):
        return np.dtype(self.order + "u2")

    @property
    def float_raw(self):
        """Dtype holding one stored float word before decoding."""
        return np.dtype("<u4") if self.name == "dec" else np.dtype(self.order + "f4")

    def decode_floats(self, raw):
        """Stored float words (any shape, ``float_raw`` dtype) -> float32 array of that shape."""
        raw = np.asarray(raw)
        if self.name != "dec":
            return np.asarray(raw, dtype=np.float32)
        swapped = ((raw >> 16) | (raw << 16)).astype("<u4")
        return swapped.view("<f4") / np.float32(4.0)

    def encode_floats(self, values):
        """Float array (any shape) -> stored bytes in this processor's float format."""
        values = np.asarray(values, dtype=np.float32)
        if self.name != "dec":
            return values.astype(self.order + "f4").tobytes()
        words = (values * np.float32(4.0)).astype("<f4").view("<u4")
        return ((words >> 16) | (words << 16)).astype("<u4").tobytes()

    def decode_ints(self, data, unsigned=False):
        """Bytes of 16-bit integers -> int32 array."""
        return np.frombuffer(data, self.uint16 if unsigned else self.int16).astype(np.int32)

    def encode_ints(self, values):
        """Integer array -> bytes of 16-bit integers (values must fit in int16 or uint16)."""
        values = np.asarray(values, dtype=np.int64)
        return (values & 0xFFFF).astype(self.uint16).tobytes()
