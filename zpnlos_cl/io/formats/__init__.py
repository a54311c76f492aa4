"""Capture readers, one module per format, each format told apart by the file's content (its
header and its fields), never by its name or extension. Every reader gives the same objects: a
:class:`~zpnlos_cl.capture.model.Capture` (single laser, or ``confocal=True``) or a
:class:`~zpnlos_cl.capture.model.MultiLaserCapture`, positions moved into the wall frame
(``frame.py``), H left in the file and read a block of bins at a time.

| format (name) | detected by | module |
|---|---|---|
| tal HDF5 (``HDF5_TAL``): T_Sx_Sy, T_Si, T_Lx_Ly_Sx_Sy, T_Li_Si, confocal | HDF5 with ``H`` | tal |
| Z-NLOS HDF5 (``HDF5_ZNLOS``): confocal 5-D, 7-D, both axis orders | HDF5 with ``data`` | znlos |
| Liu et al. (``MAT_PHASOR_FIELDS``) | MATLAB with struct ``dataset`` | liu |
| Liu et al. (``MAT_PHASOR_FIELD_DIFFRACTION``) | MATLAB with ``rect_data`` | liu |
| Stanford f-k / LCT (``MAT_FK``) | MATLAB with ``meas`` | stanford |

MATLAB files are v5 (``scipy.io``) or v7.3 (HDF5 behind a MATLAB header, ``h5py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ...capture.model import laser_captures
from ...errors import CaptureError

FORMATS = ("HDF5_TAL", "HDF5_ZNLOS", "MAT_PHASOR_FIELDS", "MAT_PHASOR_FIELD_DIFFRACTION",
           "MAT_FK")
GEOMETRY_FLAGS = {"wall_size": "--wall-size", "bin_width": "--bin-width", "tof": "--tof"}


@dataclass
class CaptureFile:
    """What a file held: the capture, its format name and a detail (tal's H_format, the
    Z-NLOS axis order, the MATLAB version)."""

    capture: object
    format: str
    detail: str


def _check_path(path) -> Path:
    path = Path(path)
    if not path.exists():
        raise CaptureError(f"capture file {path} does not exist; check the path")
    if not path.is_file():
        raise CaptureError(f"{path} is not a file; give the path of a capture file")
    return path


def open_capture(path, *, wall_size: float | None = None, bin_width: float | None = None,
                 tof=None) -> CaptureFile:
    """Read any supported capture file (see the table above), found by its content.

    ``wall_size`` (metres), ``bin_width`` (metres of path) and ``tof`` (a tof.mat with a
    ``tofgrid``) are for formats that do not store the geometry (Stanford f-k / LCT); giving one
    for a file that stores its own is refused. One-line CaptureError for anything malformed.
    """
    import h5py

    from ..hdf5 import open_hdf5
    from . import matlab

    path = _check_path(path)
    source = str(path)
    given = {k: v for k, v in (("wall_size", wall_size), ("bin_width", bin_width), ("tof", tof))
             if v is not None}
    if matlab.is_matlab(path):
        fields, version, handle = matlab.load(path, source)
        try:
            if "meas" in fields:
                from .stanford import read_meas

                tof_fields = None if tof is None else _tof_fields(tof)
                capture = read_meas(fields, source, handle, wall_size=wall_size,
                                    bin_width=bin_width, tof=tof_fields)
                return CaptureFile(capture, "MAT_FK", f"MATLAB {version}")
            _refuse_geometry(given, source)
            if "dataset" in fields:
                from .liu import read_phasor_fields

                capture = read_phasor_fields(fields, source, handle)
                return CaptureFile(capture, "MAT_PHASOR_FIELDS", f"MATLAB {version}")
            if "rect_data" in fields:
                from .liu import read_diffraction

                capture = read_diffraction(fields, source, handle)
                return CaptureFile(capture, "MAT_PHASOR_FIELD_DIFFRACTION", f"MATLAB {version}")
            raise CaptureError(f"{source} is a MATLAB file with neither 'meas' (Stanford f-k / "
                               "LCT), 'dataset' nor 'rect_data' (Liu et al.); it is not a "
                               "capture zpnlos-cl knows")
        except BaseException:
            if handle is not None:
                handle.close()
            raise
    if not h5py.is_hdf5(path):
        raise CaptureError(f"{path} is not an HDF5 file (nor a MATLAB file); give a tal or "
                           "Z-NLOS .hdf5 capture or a MATLAB .mat capture")
    f = open_hdf5(path)
    try:
        _refuse_geometry(given, source)
        if "H" in f:
            from ..hdf5 import H_FORMATS, _enum
            from .tal import read_tal

            detail = _enum(f, "H_format", H_FORMATS, source) or ""
            return CaptureFile(read_tal(f, source), "HDF5_TAL", detail)
        if "data" in f:
            from .znlos import read_znlos

            capture = read_znlos(f, source)
            first = laser_captures(capture)[0]
            return CaptureFile(capture, "HDF5_ZNLOS", first.scene_info.get("layout", ""))
        raise CaptureError(f"{source} is neither a tal capture (no 'H' dataset) nor a Z-NLOS "
                           "capture (no 'data' dataset)")
    except BaseException:
        f.close()
        raise


def read_capture(path, **geometry):
    """The capture of any supported file (:func:`open_capture`'s ``capture``)."""
    return open_capture(path, **geometry).capture


def _refuse_geometry(given: dict, source: str) -> None:
    if given:
        flags = ", ".join(GEOMETRY_FLAGS[k] for k in given)
        raise CaptureError(f"{source} stores its own geometry; {flags} is only for Stanford f-k "
                           "/ LCT files, leave it out")


def _tof_fields(tof) -> dict:
    from . import matlab

    tof = _check_path(tof)
    if not matlab.is_matlab(tof):
        raise CaptureError(f"--tof {tof} is not a MATLAB file; give the tof.mat holding tofgrid")
    fields, _, handle = matlab.load(tof, str(tof))
    try:
        value = fields.get("tofgrid")
        if value is None:
            raise CaptureError(f"--tof {tof} holds no 'tofgrid'; give the tof.mat of the capture")
        import numpy as np

        return {"tofgrid": np.asarray(value, dtype=np.float64)}
    finally:
        if handle is not None:
            handle.close()
