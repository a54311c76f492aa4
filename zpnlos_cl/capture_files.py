"""Capture and reconstruction files: the lazy histogram view, HDF5 field helpers, tal captures
and reconstructions out.

The readers (tal, Z-NLOS, Liu et al., Stanford f-k; every format detected by content) are in
:mod:`zpnlos_cl.formats`; :func:`read_capture` here is theirs. tal (``tal`` / ``mitransient``,
HDF5_TAL) keeps one dataset per field: ``H`` float32 with ``H_format`` T_Sx_Sy (time, then the
sensor grid's two axes), ``sensor_grid_xyz`` / ``laser_grid_xyz`` of ``*_grid_format`` X_Y_3
(X, Y, 3) or N_3 (N, 3), their normals, the device positions ``sensor_xyz`` / ``laser_xyz``,
``delta_t`` and ``t_start`` in metres, ``t_accounts_first_and_last_bounces`` and ``scene_info``
(a YAML string). Enums are HDF5 enum types of shape (1,) (HFormat T_Sx_Sy = 1, GridFormat N_3 =
1, X_Y_3 = 2), None is an empty dataset and a single laser point is a (1, 1, 3) grid. We write
``scene_info`` as JSON, which is YAML; on reading, a scene_info that is not JSON is kept as its
text under the key ``yaml``.

Confocal captures are written as T_Sx_Sy with ``laser_grid_xyz`` equal to ``sensor_grid_xyz``
(tal's ``is_confocal()``), multi-laser ones as T_Lx_Ly_Sx_Sy with an (L, 1, 3) laser grid.
``H`` is read lazily, a block of time bins at a time (``capture.H[k0:k1]``), and never held
twice; reading a file does not scan H's values (the reconstruction's block reads refuse NaN/inf),
and writing one refuses NaN/inf as each block is written. Every file is written to a temporary
name in its folder and renamed when complete.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .captures import MultiLaserCapture, bin_ranges, laser_captures
from .errors import CaptureError, OptionError

H_FORMATS = {"UNKNOWN": 0, "T_Sx_Sy": 1, "T_Lx_Ly_Sx_Sy": 2, "T_Si": 3, "T_Li_Si": 4}
GRID_FORMATS = {"UNKNOWN": 0, "N_3": 1, "X_Y_3": 2}
BLOCK_BYTES = 64 * 2**20  # bytes of H read or written per step


# --- the lazy histogram view --------------------------------------------------------------------

class LazyH:
    """H as ``[t, y, x]`` float32, read from a file a block of bins at a time.

    ``view[k0:k1]`` reads bins k0..k1−1 once and rearranges them (transpose, flips, sums of
    colour/bounce axes); any other index reads the bins it needs the same way.
    """

    dtype = np.dtype(np.float32)
    ndim = 3

    def __init__(self, shape: tuple[int, int, int], read, source: str = "", file=None):
        self.shape = tuple(int(s) for s in shape)
        self._read = read  # (k0, k1) -> float32 array (k1 - k0, ny, nx)
        self.source = source
        self.file = file  # the open h5py.File the blocks come from (kept open while in use)

    def __len__(self) -> int:
        return self.shape[0]

    def __getitem__(self, key):
        first, rest = (key[0], key[1:]) if isinstance(key, tuple) else (key, ())
        if isinstance(first, slice) and first.step in (None, 1):
            k0, k1, _ = first.indices(self.shape[0])
            block = self.read(k0, max(k0, k1))
        elif isinstance(first, (int, np.integer)):
            k = int(first) + (self.shape[0] if first < 0 else 0)
            if not 0 <= k < self.shape[0]:
                raise IndexError(f"bin {first} is outside H's {self.shape[0]} bins")
            block = self.read(k, k + 1)[0]
        else:
            block = self.read(0, self.shape[0])[first]
        return block[rest] if rest else block

    def read(self, k0: int, k1: int) -> np.ndarray:
        """Bins k0..k1−1 as float32 (k1 − k0, ny, nx); a damaged file gives a CaptureError."""
        try:
            return np.ascontiguousarray(self._read(k0, k1), dtype=np.float32)
        except OSError as error:
            raise CaptureError(f"cannot read H from {self.source}: {_first_line(error)}; the file "
                               "may be truncated or damaged") from error

    def __array__(self, dtype=None, copy=None):
        block = self.read(0, self.shape[0])
        return block if dtype is None else block.astype(dtype)


def bin_blocks(n_bins: int, bytes_per_bin: int):
    """Ranges ``(k0, k1)`` of about BLOCK_BYTES each."""
    return bin_ranges(n_bins, bytes_per_bin, BLOCK_BYTES)


# --- opening files ------------------------------------------------------------------------------

def _first_line(error: BaseException) -> str:
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


def open_hdf5(path):
    """Open an HDF5 file for reading; CaptureError if missing, not HDF5, truncated or unreadable."""
    import h5py

    path = Path(path)
    if not path.exists():
        raise CaptureError(f"capture file {path} does not exist; check the path")
    if not path.is_file():
        raise CaptureError(f"{path} is not a file; give the path of an .hdf5 capture")
    if not h5py.is_hdf5(path):
        raise CaptureError(f"{path} is not an HDF5 file; give a tal or Z-NLOS .hdf5 capture")
    try:
        return h5py.File(path, "r")
    except OSError as error:
        if "truncated" in str(error).lower():
            raise CaptureError(f"{path} is truncated (the file is shorter than its header says); "
                               "copy or download it again") from error
        raise CaptureError(f"cannot open {path} as HDF5: {_first_line(error)}") from error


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


# --- reading ------------------------------------------------------------------------------------

def read_capture(path, **geometry):
    """Read any capture file zpnlos-cl knows (tal / Z-NLOS HDF5, Liu et al. and Stanford f-k
    MATLAB files), told apart by content: see :mod:`zpnlos_cl.formats`. ``geometry``:
    ``wall_size``, ``bin_width`` (metres), ``tof`` for formats that do not store it.

    Only the small fields are read and checked here; H's values are not scanned: a
    reconstruction reads every bin once, a block at a time, and refuses NaN/inf as it reads
    them (``phasor_field.read_bins``), so H is read once, not twice. The file stays open as long
    as the returned capture (its H) is alive.
    """
    from .formats import read_capture as read

    return read(path, **geometry)


# --- writing ------------------------------------------------------------------------------------

def new_file_mode() -> int:
    """The mode a new file gets from ``open()``: 0666 without the process's umask bits."""
    mask = os.umask(0o077)  # the umask can only be read by setting it; restore it at once
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path in ``path``'s folder; rename it to ``path`` when the block ends,
    delete it if the block fails or is interrupted (so no half file is ever left).

    The temporary file (mkstemp makes it 0600) is given the user's normal mode, 0666 & ~umask,
    before it is handed out, so the finished file has the permissions of any file a tool writes.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise OptionError(f"cannot write {path}: folder {path.parent} does not exist; create it "
                          "first")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    except OSError as error:
        raise OptionError(f"cannot write in {path.parent}: {_first_line(error)}") from error
    try:
        os.fchmod(fd, new_file_mode())
    finally:
        os.close(fd)
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as error:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise OptionError(f"cannot write {path}: {_first_line(error)}") from error
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def json_ready(value):
    """A copy of ``value`` made of dict/list/str/float/int/bool/None (NaN and inf become None)."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    return value if value is None or isinstance(value, str) else str(value)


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


def write_capture(path, capture) -> Path:
    """Write ``capture`` as a tal HDF5 capture (HDF5_TAL, X_Y_3 grids) at ``path``.

    A single-laser capture is ``T_Sx_Sy`` with a (1, 1, 3) laser grid; a confocal one is
    ``T_Sx_Sy`` with the laser grid equal to the sensor grid (tal's ``is_confocal()``); a
    :class:`~zpnlos_cl.captures.MultiLaserCapture` of L lasers is ``T_Lx_Ly_Sx_Sy`` with H
    (T, L, 1, Nx, Ny) and an (L, 1, 3) laser grid (its scene_info is the first laser's).
    H is written (T, Nx, Ny) float32 per laser, a block of bins at a time, checked for NaN/inf;
    device positions the capture lacks are written as tal's None (an empty dataset). Exactly
    tal's fields are written (its reader refuses any other key); scene_info is stored as JSON
    text.
    """
    import h5py

    path = Path(path)
    lasers = laser_captures(capture)
    first = lasers[0]
    multi = isinstance(capture, MultiLaserCapture)
    t, ny, nx = first.H.shape
    xs, ys = np.meshgrid(first.sensor_x, first.sensor_y, indexing="ij")
    grid = np.stack([xs, ys, np.zeros_like(xs)], axis=-1).astype(np.float32)
    normals = np.ascontiguousarray(np.broadcast_to(np.array([0, 0, 1], np.float32), grid.shape))
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        shape = (t, len(lasers), 1, nx, ny) if multi else (t, nx, ny)
        H = f.create_dataset("H", shape, dtype=np.float32)
        for index, one in enumerate(lasers):
            for k0, k1 in bin_blocks(t, 4 * nx * ny):
                block = np.asarray(one.H[k0:k1], dtype=np.float32)
                if not np.all(np.isfinite(block)):
                    raise CaptureError(f"H holds NaN or inf values (bins {k0} to {k1 - 1}); clean "
                                       "the capture before writing it")
                if multi:
                    H[k0:k1, index, 0] = block.transpose(0, 2, 1)
                else:
                    H[k0:k1] = block.transpose(0, 2, 1)
        _enum_dataset(f, "H_format", H_FORMATS, "T_Lx_Ly_Sx_Sy" if multi else "T_Sx_Sy")
        _point_or_none(f, "sensor_xyz", first.sensor_device)
        f["sensor_grid_xyz"] = grid
        f["sensor_grid_normals"] = normals
        _enum_dataset(f, "sensor_grid_format", GRID_FORMATS, "X_Y_3")
        _point_or_none(f, "laser_xyz", first.laser_device)
        if first.confocal:
            f["laser_grid_xyz"] = grid
            f["laser_grid_normals"] = normals
        else:
            points = np.stack([one.laser for one in lasers]).astype(np.float32)
            f["laser_grid_xyz"] = points.reshape(len(lasers), 1, 3)
            f["laser_grid_normals"] = np.tile(np.array([0, 0, 1], np.float32),
                                              (len(lasers), 1, 1))
        _enum_dataset(f, "laser_grid_format", GRID_FORMATS, "X_Y_3")
        f["volume_format"] = h5py.Empty(np.float64)
        f["delta_t"] = np.float64(first.delta_t)
        f["t_start"] = np.float64(first.t_start)
        f["t_accounts_first_and_last_bounces"] = bool(first.t_accounts_first_and_last_bounces)
        f["scene_info"] = json.dumps(json_ready(first.scene_info))
        f.attrs["written_by"] = f"zpnlos-cl {_version()}"
    return path


def _version() -> str:
    from . import __version__

    return __version__


def file_sha256(path) -> str:
    """Hex SHA-256 of a file, read 1 MiB at a time."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for chunk in iter(lambda: stream.read(2**20), b""):
            digest.update(chunk)
    return digest.hexdigest()


@dataclass
class ReconstructionFile:
    """A reconstruction read back from a file: the volume, its axes (m) and its attributes."""

    volume: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    attrs: dict = field(default_factory=dict)


def write_reconstruction(path, recon, capture_path=None, attrs: dict | None = None) -> Path:
    """Write a Reconstruction as HDF5: ``volume`` [z, y, x] float32, axes ``x``, ``y``, ``z``
    (metres) and root attributes: its summary (lens, storage, backend, device, wavelength_m,
    cycles, timings_s as JSON, bank_bytes, ...), ``capture_file`` and ``capture_sha256`` (of
    ``capture_path``, empty when not given) and ``version`` (the package version).

    ``attrs``: extra root attributes (numbers, strings; a dict is stored as JSON text, None as
    an empty attribute), written with the others, so they are in the file when it appears; give
    them names of their own (``batch_options``...), not the standard ones."""
    shape = tuple(int(s) for s in recon.volume.shape)
    with reconstruction_writer(path, shape, capture_path) as writer:
        for k0, k1 in bin_blocks(shape[0], 4 * shape[1] * shape[2]):
            writer.volume[k0:k1] = np.asarray(recon.volume[k0:k1], dtype=np.float32)
        writer.finish(recon, attrs)
    return Path(path)


class ReconstructionWriter:
    """A reconstruction file being written: its ``volume`` dataset (float32 [z, y, x], chunked
    one plane per chunk) is filled as planes are made, then :meth:`finish` adds the axes and
    attributes of the finished Reconstruction."""

    def __init__(self, handle, shape: tuple[int, int, int], capture_name, digest):
        self.file, self.capture_name, self.digest = handle, capture_name, digest
        self.volume = handle.create_dataset("volume", shape, dtype=np.float32,
                                            chunks=(1,) + tuple(shape[1:]))
        self.finished = False

    def finish(self, recon, attrs: dict | None = None) -> None:
        """Write the axes and attributes of ``recon`` (whose volume is this file's), and the
        extra root attributes ``attrs`` (see :func:`write_reconstruction`)."""
        import h5py

        for name in ("x", "y", "z"):
            self.file[name] = np.asarray(getattr(recon, name), dtype=np.float64)
        attrs = dict(recon.summary(), capture_file=self.capture_name,
                     capture_sha256=self.digest, version=_version(), **(attrs or {}))
        for key, value in attrs.items():
            if value is None:
                self.file.attrs[key] = h5py.Empty(np.float64)
            elif isinstance(value, dict):
                self.file.attrs[key] = json.dumps(json_ready(value))
            else:
                self.file.attrs[key] = value
        self.finished = True


@contextlib.contextmanager
def reconstruction_writer(path, shape: tuple[int, int, int], capture_path=None):
    """A :class:`ReconstructionWriter` for ``path``: the file appears, whole, only when the block
    ends after :meth:`~ReconstructionWriter.finish`; otherwise (an error, Ctrl-C, no finish)
    nothing is left. ``capture_path``: the capture the volume comes from (its name and SHA-256
    go into the attributes)."""
    import h5py

    capture_name = digest = None
    if capture_path is not None:
        if not Path(capture_path).is_file():
            raise CaptureError(f"capture file {capture_path} does not exist; give the capture "
                               "the volume was reconstructed from")
        capture_name, digest = Path(capture_path).name, file_sha256(capture_path)
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as handle:
            writer = ReconstructionWriter(handle, tuple(int(s) for s in shape), capture_name,
                                          digest)
            yield writer
        if not writer.finished:
            raise RuntimeError(f"the reconstruction for {path} was not finished")


JSON_ATTRS = ("timings_s",)


def read_reconstruction(path) -> ReconstructionFile:
    """Read a file written by :func:`write_reconstruction` (volume loaded into memory)."""
    import h5py

    source = str(path)
    with open_hdf5(path) as f:
        volume = _dataset(f, "volume", source)
        if volume.ndim != 3:
            raise CaptureError(f"{source}: 'volume' has shape {volume.shape}; it must be [z, y, x]")
        axes = [_array(f, n, source) for n in ("x", "y", "z")]
        if tuple(len(a) for a in axes[::-1]) != volume.shape:
            raise CaptureError(f"{source}: axes z, y, x of lengths "
                               f"{[len(a) for a in axes[::-1]]} do not match volume {volume.shape}")
        try:
            data = np.asarray(volume[()], dtype=np.float32)
        except OSError as error:
            raise CaptureError(f"cannot read the volume from {source}: {_first_line(error)}") \
                from error
        attrs = {}
        for key, value in f.attrs.items():
            if isinstance(value, h5py.Empty):
                value = None
            elif isinstance(value, bytes):
                value = value.decode()
            elif isinstance(value, np.ndarray):
                value = value.tolist()
            elif isinstance(value, np.generic):
                value = value.item()
            attrs[key] = json.loads(value) if key in JSON_ATTRS and value else value
    return ReconstructionFile(data, *axes, attrs=attrs)
