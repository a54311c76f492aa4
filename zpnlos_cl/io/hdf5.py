"""HDF5 field helpers shared by the readers and writers, and tal's field conventions.

tal (``tal`` / ``mitransient``, HDF5_TAL) keeps one dataset per field. Enums are HDF5 enum
types of shape (1,) (HFormat T_Sx_Sy = 1, GridFormat N_3 = 1, X_Y_3 = 2), None is an empty
dataset. We write ``scene_info`` as JSON, which is YAML; on reading, a scene_info that is not
JSON is kept as its text under the key ``yaml``. A field that is missing, empty where it is
required, of the wrong type or holding NaN/inf is a one-line CaptureError naming it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal, overload

import numpy as np

from ..errors import CaptureError, first_line

H_FORMATS = {"UNKNOWN": 0, "T_Sx_Sy": 1, "T_Lx_Ly_Sx_Sy": 2, "T_Si": 3, "T_Li_Si": 4}

GRID_FORMATS = {"UNKNOWN": 0, "N_3": 1, "X_Y_3": 2}


SIGNATURE = b"\x89HDF\r\n\x1a\n"  # the superblock's first 8 bytes


def is_hdf5(path) -> bool:
    """Whether ``path`` holds an HDF5 file: its superblock signature at byte 0 or at 512, 1024,
    2048, … (after a user block, as MATLAB v7.3 files have one of 512 bytes), where the HDF5
    library looks for it; without importing h5py (a v5 MATLAB file never needs it). OSError
    where the file cannot be read."""
    with open(path, "rb") as stream:
        size = stream.seek(0, 2)
        offset = 0
        while offset + len(SIGNATURE) <= size:
            stream.seek(offset)
            if stream.read(len(SIGNATURE)) == SIGNATURE:
                return True
            offset = 512 if offset == 0 else 2 * offset
    return False


def open_hdf5(path):
    """Open an HDF5 file for reading; CaptureError if missing, not HDF5, truncated or unreadable."""
    import h5py

    path = Path(path)
    if not path.exists():
        raise CaptureError(f"capture file {path} does not exist; check the path")
    if not path.is_file():
        raise CaptureError(f"{path} is not a file; give the path of an .hdf5 capture")
    if not is_hdf5(path):
        raise CaptureError(f"{path} is not an HDF5 file; give a tal or Z-NLOS .hdf5 capture")
    try:
        return h5py.File(path, "r")
    except OSError as error:
        if "truncated" in str(error).lower():
            raise CaptureError(f"{path} is truncated (the file is shorter than its header says); "
                               "copy or download it again") from error
        raise CaptureError(f"cannot open {path} as HDF5: {first_line(error)}") from error


def _dataset(f, name: str, source: str, required: bool = True):
    """The dataset ``name``, or None when it is absent or empty (tal's None) and not required."""
    import h5py

    item = f.get(name)
    if item is not None and not isinstance(item, h5py.Dataset):
        raise CaptureError(f"{source}: '{name}' is a {type(item).__name__}, not a dataset")
    if item is None or item.shape is None:
        if required:
            state = "missing" if item is None else "empty"
            raise CaptureError(f"{source}: field '{name}' is {state}; the file is not a complete "
                               "capture")
        return None
    return item


@overload
def _array(f, name: str, source: str, required: Literal[True] = True) -> np.ndarray: ...
@overload
def _array(f, name: str, source: str, required: bool) -> np.ndarray | None: ...
def _array(f, name: str, source: str, required: bool = True) -> np.ndarray | None:
    """A small numeric field as float64, or None (absent / empty and not required)."""
    ds = _dataset(f, name, source, required)
    if ds is None:
        return None
    if ds.dtype.kind not in "fiub":
        raise CaptureError(f"{source}: field '{name}' has dtype {ds.dtype}; it must be numeric")
    value = np.asarray(ds[()], dtype=np.float64)
    if not np.all(np.isfinite(value)):
        raise CaptureError(f"{source}: field '{name}' holds NaN or inf values")
    return value


@overload
def _scalar(f, name: str, source: str, required: Literal[True] = True) -> float: ...
@overload
def _scalar(f, name: str, source: str, required: bool) -> float | None: ...
def _scalar(f, name: str, source: str, required: bool = True) -> float | None:
    value = _array(f, name, source, required)
    if value is None:
        return None
    if value.size != 1:
        raise CaptureError(f"{source}: field '{name}' must be one number, got shape {value.shape}")
    return float(value.reshape(-1)[0])


def _enum(f, name: str, table: dict, source: str) -> str | None:
    """The member name of an enum field (HDF5 enum type, or tal's integer value); None if absent."""
    import h5py

    ds = _dataset(f, name, source, required=False)
    if ds is None:
        return None
    if ds.dtype.kind not in "iu":
        raise CaptureError(f"{source}: field '{name}' has dtype {ds.dtype}; it must be an enum")
    value = int(np.asarray(ds[()]).reshape(-1)[0])
    members = h5py.check_enum_dtype(ds.dtype) or table
    for member, number in members.items():
        if number == value:
            return member
    raise CaptureError(f"{source}: field '{name}' has the unknown value {value}")


def _text(f, name: str) -> str | None:
    import h5py

    item = f.get(name)
    if not isinstance(item, h5py.Dataset) or item.shape is None:
        return None
    value = item[()]
    if isinstance(value, np.ndarray):
        value = value.reshape(-1)[0] if value.size else b""
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)


def parse_scene_info(text: str | None) -> dict:
    """scene_info from its stored text: JSON (what we write), else ``{"yaml": text}``."""
    if not text or not text.strip():
        return {}
    try:
        value = json.loads(text)
    except ValueError:
        return {"yaml": text}
    return value if isinstance(value, dict) else {"value": value}


def _enum_dataset(f, name: str, table: dict, member: str) -> None:
    import h5py

    ds = f.create_dataset(name, (1,), dtype=h5py.enum_dtype(table, basetype="i"))
    ds[0] = table[member]


def _point_or_none(f, name: str, value) -> None:
    import h5py

    if value is None:
        f[name] = h5py.Empty(np.float64)
    else:
        f[name] = np.asarray(value, dtype=np.float32).reshape(3)
