"""Read and write NumPy ``.npz`` archives of float64 arrays and strings with the standard library only.

The network files are ``.npz`` (numpy's ``np.load`` reads them); the estimator FMU reads them in hosts that have no
numpy. Supported: little-endian float64 (``<f8``) arrays of any shape in C order, and 0-d unicode strings (``<U``),
in ``.npy`` format versions 1.0 to 3.0. Anything else is a :class:`ValueError` saying what.
"""

from __future__ import annotations

import ast
import io
import math
import struct
import zipfile
from array import array
from dataclasses import dataclass
from pathlib import Path

MAGIC = b"\x93NUMPY"


@dataclass(frozen=True)
class Array:
    """A float64 array: its shape and its values, flat, in C order."""

    shape: tuple[int, ...]
    values: tuple[float, ...]

    def rows(self) -> tuple[tuple[float, ...], ...]:
        """A 2-D array as a tuple of rows."""
        if len(self.shape) != 2:
            raise ValueError(f"expected a 2-D array, got shape {self.shape}")
        n = self.shape[1]
        return tuple(self.values[i * n : (i + 1) * n] for i in range(self.shape[0]))


def read(path: str | Path) -> dict[str, Array | str]:
    """The arrays and strings of an ``.npz`` archive, by name (without ``.npy``)."""
    result: dict[str, Array | str] = {}
    with zipfile.ZipFile(path) as archive:
        for name in archive.namelist():
            if not name.endswith(".npy"):
                raise ValueError(f"archive entry {name!r} is not an .npy array")
            result[name[:-4]] = _parse(archive.read(name), name)
    return result


def write(path: str | Path, entries: dict[str, Array | str]) -> None:
    """Write ``entries`` as an uncompressed ``.npz`` archive (the layout ``np.savez`` writes)."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as archive:
        for name, value in entries.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))  # no timestamp: same bytes twice
            archive.writestr(info, _format(value))


def _parse(data: bytes, name: str) -> Array | str:
    if not data.startswith(MAGIC) or len(data) < 10:
        raise ValueError(f"{name}: not an .npy array (bad magic)")
    major = data[6]
    if major == 1:
        (header_length,), start = struct.unpack("<H", data[8:10]), 10
    elif major in (2, 3):
        (header_length,), start = struct.unpack("<I", data[8:12]), 12
    else:
        raise ValueError(f"{name}: .npy format version {major} is not supported")
    try:
        header = ast.literal_eval(data[start : start + header_length].decode("utf-8" if major == 3 else "latin-1"))
        descr, fortran, shape = header["descr"], header["fortran_order"], tuple(header["shape"])
    except (ValueError, SyntaxError, KeyError, TypeError, UnicodeDecodeError):
        raise ValueError(f"{name}: the .npy header is not readable") from None
    if fortran:
        raise ValueError(f"{name}: Fortran-ordered arrays are not supported")
    if not all(isinstance(n, int) and n >= 0 for n in shape):
        raise ValueError(f"{name}: bad shape {shape!r}")
    body = data[start + header_length :]
    count = math.prod(shape)
    if descr == "<f8":
        if len(body) != 8 * count:
            raise ValueError(f"{name}: {len(body)} bytes of data for {count} float64 values (truncated?)")
        values = array("d")
        values.frombytes(body)
        if struct.pack("=d", 1.0) != struct.pack("<d", 1.0):  # a big-endian machine reads little-endian data
            values.byteswap()
        return Array(shape, tuple(values))
    if isinstance(descr, str) and descr.startswith("<U") and shape == ():
        width = int(descr[2:])
        if len(body) != 4 * width:
            raise ValueError(f"{name}: {len(body)} bytes of data for a string of {width} characters (truncated?)")
        return body.decode("utf-32-le").rstrip("\x00")
    raise ValueError(f"{name}: dtype {descr!r} with shape {shape} is not supported (float64 arrays, 0-d strings)")


def _format(value: Array | str) -> bytes:
    if isinstance(value, str):
        width = max(1, len(value))
        descr, shape, body = f"<U{width}", (), value.ljust(width, "\x00").encode("utf-32-le")
    else:
        if len(value.values) != math.prod(value.shape):
            raise ValueError(f"{len(value.values)} values do not fill the shape {value.shape}")
        descr, shape = "<f8", value.shape
        body = struct.pack(f"<{len(value.values)}d", *value.values)
    header = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape!r}, }}"
    padding = 64 - (10 + len(header) + 1) % 64  # the data starts on a 64-byte boundary, as numpy writes it
    header = header + " " * (padding % 64) + "\n"
    stream = io.BytesIO()
    stream.write(MAGIC + bytes([1, 0]) + struct.pack("<H", len(header)) + header.encode("latin-1"))
    stream.write(body)
    return stream.getvalue()
