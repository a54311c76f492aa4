"""The numeric arrays of a MATLAB v5 .mat file, read from its bytes without ``scipy.io``.

Importing ``scipy.io`` costs about 0.08 s (it loads ``scipy.sparse``): a tenth of a warm
``zpnlos reconstruct`` of a light-cone-transform release's capture, whose files hold nothing but
numeric arrays. Such a file is read here; a file holding anything else (a struct, cell, char,
sparse, object or function array), or one this reader cannot parse, is left to ``scipy.io``
(:func:`read_numeric` returns None), which also gives the error for a damaged file.

The layout (MathWorks, "MAT-File Format", the Level 5 chapter): a 128-byte header whose last two
bytes say the byte order (``IM``: little-endian), then one data element per variable. An element
is an 8-byte tag (its type and byte count, each a uint32; a *small* element packs both into the
first 4 bytes, as two uint16, and its up to 4 bytes of data into the next 4) and its data,
padded to 8 bytes. A variable is an ``miMATRIX`` element, or an ``miCOMPRESSED`` one holding a
zlib stream of one. An ``miMATRIX`` holds, as elements of their own, the array flags (the class
in the low byte, bit 9 logical, bit 11 complex), the dimensions (int32), the name (int8) and the
real, then the imaginary part, each in any numeric type: MATLAB stores a double array of whole
numbers as uint8 or uint16, for one.

An array comes back as ``scipy.io.loadmat(path, squeeze_me=False)`` gives it: in the type it is
stored in (loadmat's default ``mat_dtype=False``), in the stored shape (two axes at least),
column-major; a complex one as complex64 from 4-byte parts, else complex128; a logical one as
its stored uint8. Arrays are read-only views of the file's (decompressed) bytes, in the
machine's byte order.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

HEADER_BYTES = 128
BYTE_ORDERS = {b"IM": "<", b"MI": ">"}  # the header's last two bytes
MI_MATRIX, MI_COMPRESSED, MI_UINT32 = 14, 15, 6
MI_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 9: "f8",
            12: "i8", 13: "u8"}  # numeric element types: their NumPy codes
MI_NAMES = (1, 16)  # int8 (the standard) or utf8 (some writers): a name's element type
MI_DIMS = (5, 6)  # int32 (the standard) or uint32
NUMERIC_CLASSES = range(6, 16)  # mxDOUBLE_CLASS … mxUINT64_CLASS
PEEK_BYTES = 24  # a variable's tag and array flags: all that tells its class
COMPLEX = 1 << 11  # the array-flags bit of a complex array
MAX_RATIO = 1032  # deflate's largest inflated / compressed ratio: a damaged tag allocates no more


class NotNumeric(Exception):
    """A variable or a byte sequence that this reader leaves to scipy.io."""


def read_numeric(path) -> dict[str, np.ndarray] | None:
    """``{name: array}`` of a v5 file whose variables are all numeric arrays (module notes);
    None for any other file (another version, a variable of another kind, a file that cannot
    be parsed), to be read by ``scipy.io``."""
    data = memoryview(Path(path).read_bytes())
    order = BYTE_ORDERS.get(bytes(data[HEADER_BYTES - 2:HEADER_BYTES]))
    if len(data) < HEADER_BYTES or order is None:
        return None
    try:
        return dict(_variables(data, order))
    except (NotNumeric, struct.error, zlib.error, ValueError):
        return None


def _variables(data: memoryview, order: str):
    """``(name, array)`` of each top-level element after the header."""
    position = HEADER_BYTES
    while position < len(data):
        kind, count = struct.unpack_from(order + "II", data, position)
        body = _part(data, position + 8, count)
        position += 8 + count  # a top-level element is not padded
        if kind == MI_COMPRESSED:
            inflated = _check_class(zlib.decompressobj().decompress(body, PEEK_BYTES), order)
            # inflated into one buffer of the size its tag states (no growing and joining)
            inner = memoryview(zlib.decompress(body, bufsize=min(inflated, MAX_RATIO * count)))
            kind, count = struct.unpack_from(order + "II", inner, 0)
            body = _part(inner, 8, count)
        if kind != MI_MATRIX:
            raise NotNumeric(f"a top-level element of type {kind}")
        yield _matrix(body, order)


def _check_class(head: bytes, order: str) -> int:
    """NotNumeric unless ``head``, the first bytes of a variable's element (its tag and array
    flags), is a numeric array's: a struct or cell is told before it is inflated whole. Returns
    the element's size in bytes, its tag's included."""
    kind, count = struct.unpack_from(order + "II", head, 0)
    if kind != MI_MATRIX:
        raise NotNumeric("a variable that is not an array")
    _numeric_flags(head, 8, order)
    return 8 + count


def _numeric_flags(data, position: int, order: str) -> int:
    """The array flags (an element of two uint32) at ``position``: NotNumeric unless they are a
    numeric array's."""
    kind, count, flags, _ = struct.unpack_from(order + "IIII", data, position)
    if kind != MI_UINT32 or count != 8:
        raise NotNumeric("array flags that are not two uint32")
    if flags & 0xFF not in NUMERIC_CLASSES:
        raise NotNumeric(f"an array of class {flags & 0xFF}")
    return flags


def _part(data: memoryview, start: int, count: int) -> memoryview:
    if count < 0 or start + count > len(data):
        raise NotNumeric("an element runs past the end of its data (a truncated file)")
    return data[start:start + count]


def _element(data: memoryview, position: int, order: str) -> tuple[int, memoryview, int]:
    """``(type, data, next position)`` of the element at ``position`` (small or full)."""
    (word,) = struct.unpack_from(order + "I", data, position)
    if word >> 16:  # a small element: its byte count in the upper 16 bits, its data after
        count = word >> 16
        if count > 4:
            raise NotNumeric("a small element of more than 4 bytes")
        return word & 0xFFFF, _part(data, position + 4, count), position + 8
    kind, count = struct.unpack_from(order + "II", data, position)
    return kind, _part(data, position + 8, count), position + 8 + count + (-count % 8)


def _matrix(body: memoryview, order: str) -> tuple[str, np.ndarray]:
    """The name and array of one ``miMATRIX`` element's contents."""
    flags = _numeric_flags(body, 0, order)
    kind, dims_data, position = _element(body, 16, order)
    if kind not in MI_DIMS:
        raise NotNumeric("dimensions that are not int32")
    dims = tuple(int(d) for d in np.frombuffer(dims_data, order + "i4"))
    kind, name, position = _element(body, position, order)
    if kind not in MI_NAMES:
        raise NotNumeric("a name that is not int8")
    real, position = _numbers(body, position, order)
    if flags & COMPLEX:
        imag, position = _numbers(body, position, order)
        values = real.astype(np.complex64 if real.itemsize == 4 else np.complex128)
        values.imag = imag
        real = values
    if len(dims) < 2 or real.size != np.prod(dims):
        raise NotNumeric(f"{real.size} values for dimensions {dims}")
    return bytes(name).decode("latin1"), real.reshape(dims, order="F")


def _numbers(body: memoryview, position: int, order: str) -> tuple[np.ndarray, int]:
    """The numeric element at ``position`` as a 1-D array in the machine's byte order."""
    kind, data, position = _element(body, position, order)
    if kind not in MI_TYPES:
        raise NotNumeric(f"values of element type {kind}")
    dtype = np.dtype(order + MI_TYPES[kind])
    if len(data) % dtype.itemsize:
        raise NotNumeric("values that do not fill their type")
    values = np.frombuffer(data, dtype)
    return (values if dtype.isnative else values.astype(dtype.newbyteorder("="))), position
