"""MATLAB .mat files, v5 (through ``scipy.io``, or :mod:`.mat5` where every variable is a numeric
array) and v7.3 (HDF5, through ``h5py``), read the same way.

Every array is given in MATLAB's own index order, whatever the version: scipy returns that order;
a v7.3 file stores arrays column-major, so h5py sees every shape reversed, and
:class:`MatlabArray` reverses it back (lazily: a slice reads only its part). Structs are dicts of
their fields. v5 files are read whole into memory (scipy has no lazy reader); v7.3 arrays stay in
the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ...errors import CaptureError
from ..hdf5 import is_hdf5
from . import mat5

if TYPE_CHECKING:
    import h5py

HEADER = b"MATLAB "  # the 116-byte text header of v5 and v7.3 files starts so


def is_matlab(path) -> bool:
    """Whether the file starts with a MATLAB v5 / v7.3 text header."""
    with open(path, "rb") as stream:
        return stream.read(len(HEADER)) == HEADER


class MatlabArray:
    """A v7.3 (HDF5) dataset in MATLAB index order: ``shape`` reversed, ``a[i, j, k]`` reading
    ``dataset[k, j, i]``."""

    def __init__(self, dataset):
        self.dataset = dataset
        self.shape = tuple(reversed(dataset.shape))
        self.ndim = len(self.shape)
        self.dtype = dataset.dtype

    def __getitem__(self, key):
        key = key if isinstance(key, tuple) else (key,)
        key = key + (slice(None),) * (self.ndim - len(key))
        block = np.asarray(self.dataset[tuple(reversed(key))])
        return block.T if block.ndim > 1 else block

    def __array__(self, dtype=None, copy=None):
        block = np.asarray(self.dataset[()]).T
        return block if dtype is None else block.astype(dtype)


def _v73(item):
    import h5py

    if isinstance(item, h5py.Group):
        return {k: _v73(v) for k, v in item.items() if not k.startswith("#")}
    if item.shape is None or item.attrs.get("MATLAB_empty", 0):
        return None
    return MatlabArray(item)


def _v5(value):
    if isinstance(value, np.ndarray) and value.dtype.names:  # a struct (array of records)
        if value.size != 1:
            raise CaptureError(f"a struct array of {value.size} elements is not a capture field")
        record = value.reshape(-1)[0]
        return {name: _v5(record[name]) for name in value.dtype.names}
    if isinstance(value, np.ndarray) and value.dtype == object and value.size == 1:
        return _v5(value.reshape(-1)[0])
    return value


def load(path, source: str) -> tuple[dict, str, h5py.File | None]:
    """``(fields, version, handle)``: the file's variables (arrays in MATLAB order, structs as
    dicts), "v5" or "v7.3", and the open h5py file of a v7.3 file (None for v5)."""
    if is_hdf5(path):
        import h5py

        try:
            handle = h5py.File(path, "r")
        except OSError as error:
            raise CaptureError(f"cannot open {source} as a MATLAB v7.3 file: "
                               f"{str(error).splitlines()[0] if str(error) else error}") from error
        return {k: _v73(v) for k, v in handle.items() if not k.startswith("#")}, "v7.3", handle
    numeric = mat5.read_numeric(path)  # a file of numeric arrays alone, without scipy.io
    if numeric is not None:
        return numeric, "v5", None
    import scipy.io

    try:
        raw = scipy.io.loadmat(str(Path(path)), squeeze_me=False, struct_as_record=True)
    except Exception as error:  # scipy raises many kinds for a damaged file
        text = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise CaptureError(f"cannot read {source} as a MATLAB file: {text}; the file may be "
                           "truncated or damaged") from error
    return {k: _v5(v) for k, v in raw.items() if not k.startswith("__")}, "v5", None


def field(fields: dict, name: str, source: str, where: str = "", required: bool = True):
    """A variable (or struct field) as it is stored; CaptureError naming it when missing."""
    value = fields.get(name)
    if value is None and required:
        raise CaptureError(f"{source}: field '{where}{name}' is missing; the file is not a "
                           "complete capture of its format")
    return value


def numbers(fields: dict, name: str, source: str, where: str = "", required: bool = True):
    """A small numeric field read into memory as float64 (MATLAB order); None if absent."""
    value = field(fields, name, source, where, required)
    if value is None:
        return None
    if isinstance(value, dict):
        raise CaptureError(f"{source}: '{where}{name}' is a struct; it must be numbers")
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise CaptureError(f"{source}: '{where}{name}' is not numeric") from None
    if not np.all(np.isfinite(array)):
        raise CaptureError(f"{source}: field '{where}{name}' holds NaN or inf values")
    return array


def scalar(fields: dict, name: str, source: str, where: str = "", required: bool = True):
    value = numbers(fields, name, source, where, required)
    if value is None:
        return None
    if value.size != 1:
        raise CaptureError(f"{source}: field '{where}{name}' must be one number, got shape "
                           f"{value.shape}")
    return float(value.reshape(-1)[0])


def square_scan(fields: dict, name: str, source: str, why: str):
    """The confocal scan ``name`` (N x N x T histograms, :func:`histograms`) of a release whose
    code scans square walls; ``why`` (e.g. "the release's code assumes it") ends the one-line
    error for another shape."""
    data = histograms(fields, name, source, 3)
    n1, n2, _ = data.shape
    if n1 != n2:
        raise CaptureError(f"{source}: {name} is {n1}x{n2} wall points; {why}")
    return data


def histograms(fields: dict, name: str, source: str, ndim: int, where: str = ""):
    """A large real array (kept lazy in a v7.3 file), with ``ndim`` axes after dropping
    trailing singleton axes past ``ndim`` (MATLAB drops them itself)."""
    value = field(fields, name, source, where)
    if isinstance(value, dict):
        raise CaptureError(f"{source}: '{where}{name}' is a struct; it must be an array")
    value = value if isinstance(value, MatlabArray) else np.asarray(value)
    if value.dtype.kind not in "fiu":
        raise CaptureError(f"{source}: '{where}{name}' has dtype {value.dtype}; it must hold "
                           "real numbers")
    if len(value.shape) < ndim and isinstance(value, np.ndarray):
        value = value.reshape(value.shape + (1,) * (ndim - len(value.shape)))
    if len(value.shape) != ndim:
        raise CaptureError(f"{source}: '{where}{name}' has shape {value.shape}; it must have "
                           f"{ndim} axes")
    if (isinstance(value, np.ndarray) and value.dtype.kind == "f"  # integers are finite
            and not np.all(np.isfinite(value))):
        raise CaptureError(f"{source}: '{where}{name}' holds NaN or inf values; clean the "
                           "capture first")
    return value


def time_first(block) -> np.ndarray:
    """``block`` (an array whose last axis is time, as MATLAB releases store histograms) with
    time moved first, as a view in the stored type: :class:`~zpnlos_cl.capture.lazy.LazyH`
    then casts and arranges it into ``[t, y, x]`` float32 in one pass (into the wall's order
    directly; a float32 copy in this order first, then the arranging copy, took twice as long
    on a 64² × 2048-bin scan)."""
    return np.moveaxis(np.asarray(block), -1, 0)


def bins_first(block) -> np.ndarray:
    """``block`` (an array whose last axis is time, as MATLAB releases store histograms) as
    float32 with time first, C-contiguous: moved and cast in one pass into a fresh array (a cast,
    then a transposing copy of the cast, took ten times as long on a 64² × 2048-bin scan)."""
    block = np.asarray(block)
    out = np.empty((block.shape[-1],) + block.shape[:-1], np.float32)
    out[...] = np.moveaxis(block, -1, 0)
    return out


def points(value: np.ndarray, count: int | None, name: str, source: str) -> np.ndarray:
    """Positions stored (n, 3) or (3, n) as (n, 3); ``count`` points expected (None: any)."""
    value = np.asarray(value, dtype=np.float64)
    if value.size == 3:
        value = value.reshape(1, 3)
    elif value.ndim == 2 and value.shape[0] == 3 and value.shape[1] != 3:
        value = value.T
    if value.ndim != 2 or value.shape[1] != 3 or (count is not None and len(value) != count):
        raise CaptureError(f"{source}: {name} has shape {value.shape}; it must hold "
                           f"{'' if count is None else count} (x, y, z) points")
    return value
