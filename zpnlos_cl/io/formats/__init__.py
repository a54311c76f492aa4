"""Capture readers, one module per format, each format told apart by the file's content (its
header and its fields), never by its name or extension. Every reader gives the same objects: a
:class:`~zpnlos_cl.capture.model.Capture` (single laser, or ``confocal=True``), a
:class:`~zpnlos_cl.capture.model.MultiLaserCapture`, or for a file of frames a
:class:`~zpnlos_cl.capture.sequence.CaptureSequence`; positions moved into the wall frame
(``frame.py``), H left in the file and read a block of bins at a time.

| format (name) | detected by | module |
|---|---|---|
| tal HDF5 (``HDF5_TAL``): T_Sx_Sy, T_Si, T_Lx_Ly_Sx_Sy, T_Li_Si, confocal | HDF5 with ``H`` | tal |
| Z-NLOS (``HDF5_ZNLOS``): 4–7-D, ``data order``, either laser order | HDF5 with ``data`` | znlos |
| Liu et al. 2019 (``MAT_PHASOR_FIELDS``) | MATLAB with struct ``dataset`` | liu |
| Liu et al. 2020 (``MAT_PHASOR_FIELD_DIFFRACTION``) | MATLAB: ``rect_data``, ``SPAD_index`` | liu |
| light-cone transform release (``MAT_LCT``) | MATLAB with ``rect_data`` and ``width`` | lct |
| f-k release (``MAT_FK``): 3-D meas, 4-D interactive sequences | MATLAB with ``meas`` | stanford |
| Wu et al. 2021, 1.43 km (``MAT_WU2021``) | MATLAB with ``sig_in`` | wu |
| Xiao et al., 18 m (``MAT_XIAO18M``) | MATLAB with ``sig`` | xiao |
| Ahn et al. 2019, ConvNLOS (``MAT_CONVNLOS``) | MATLAB with struct ``NLOSDATA`` | ahn |

MATLAB files are v5 (``scipy.io``) or v7.3 (HDF5 behind a MATLAB header, ``h5py``). Each module
names the upstream code whose reading it follows; every reading records the conventions it
applied in ``scene_info["conventions"]`` (shown by ``zpnlos info``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import import_module
from pathlib import Path
from typing import TYPE_CHECKING

from ...capture.model import laser_captures
from ...errors import CaptureError, first_line

if TYPE_CHECKING:
    from ...capture.model import Capture, MultiLaserCapture
    from ...capture.sequence import CaptureSequence

FORMATS = ("HDF5_TAL", "HDF5_ZNLOS", "MAT_PHASOR_FIELDS", "MAT_PHASOR_FIELD_DIFFRACTION",
           "MAT_LCT", "MAT_FK", "MAT_WU2021", "MAT_XIAO18M", "MAT_CONVNLOS")
MEASURED = {"MAT_WU2021": ("wu", "read_wu"), "MAT_XIAO18M": ("xiao", "read_xiao"),
            "MAT_CONVNLOS": ("ahn", "read_convnlos")}  # format: (module, reader)
READ_FLAGS = {"wall_size": "--wall-size", "bin_width": "--bin-width", "tof": "--tof",
              "rectified": "--rectified"}
TAKES = {"MAT_FK": ("wall_size", "bin_width", "tof", "rectified"), "MAT_LCT": ("bin_width",),
         "MAT_XIAO18M": ("wall_size", "bin_width")}


@dataclass
class CaptureFile:
    """What a file held: the capture (a Capture, MultiLaserCapture or CaptureSequence), its
    format name, a detail (tal's H_format, the Z-NLOS axis order, the MATLAB version) and the
    conventions its reader applied (index base, axis order, rectified or not, the bin width's
    source)."""

    capture: Capture | MultiLaserCapture | CaptureSequence
    format: str
    detail: str
    conventions: dict = field(default_factory=dict)


def _check_path(path) -> Path:
    path = Path(path)
    if not path.exists():
        raise CaptureError(f"capture file {path} does not exist; check the path")
    if not path.is_file():
        raise CaptureError(f"{path} is not a file; give the path of a capture file")
    return path


def open_capture(path, *, wall_size: float | None = None, bin_width: float | None = None,
                 tof=None, rectified: bool = False) -> CaptureFile:
    """Read any supported capture file (see the table above), found by its content.

    ``wall_size`` (metres), ``bin_width`` (metres of path), ``tof`` (the tof.mat holding a
    ``tofgrid``) and ``rectified`` (the meas is already aligned: no tofgrid needed) are for the
    Stanford f-k files, which do not store their geometry; ``bin_width`` also replaces the
    light-cone transform release's 4 ps. Giving one to a file that stores its own is refused.
    One-line CaptureError for anything malformed.
    """
    from ..hdf5 import is_hdf5, open_hdf5
    from . import matlab

    path = _check_path(path)
    source = str(path)
    given = {k: v for k, v in (("wall_size", wall_size), ("bin_width", bin_width), ("tof", tof),
                               ("rectified", rectified or None)) if v is not None}
    try:
        is_matlab, hdf5 = matlab.is_matlab(path), is_hdf5(path)
    except OSError as error:
        raise CaptureError(f"cannot read {path}: {first_line(error)}; check the file's "
                           "permissions") from error
    if is_matlab:
        fields, version, handle = matlab.load(path, source)
        try:
            name = _matlab_format(fields, source)
            _refuse_flags(given, name, source)
            reading = _read_matlab(name, fields, source, handle, wall_size=wall_size,
                                   bin_width=bin_width, tof=tof, rectified=rectified)
            return CaptureFile(reading.capture, name, f"MATLAB {version}", reading.conventions)
        except BaseException:
            if handle is not None:
                handle.close()
            raise
    if not hdf5:
        raise CaptureError(f"{path} is not an HDF5 file (nor a MATLAB file); give a tal or "
                           "Z-NLOS .hdf5 capture or a MATLAB .mat capture")
    f = open_hdf5(path)
    try:
        if "H" in f:
            from ..hdf5 import H_FORMATS, _enum
            from .tal import read_tal

            _refuse_flags(given, "HDF5_TAL", source)
            detail = _enum(f, "H_format", H_FORMATS, source) or ""
            reading = read_tal(f, source)
            return CaptureFile(reading.capture, "HDF5_TAL", detail, reading.conventions)
        if "data" in f:
            from .znlos import read_znlos

            _refuse_flags(given, "HDF5_ZNLOS", source)
            reading = read_znlos(f, source)
            first = laser_captures(reading.capture)[0]
            return CaptureFile(reading.capture, "HDF5_ZNLOS", first.scene_info.get("layout", ""),
                               reading.conventions)
        raise CaptureError(f"{source} is neither a tal capture (no 'H' dataset) nor a Z-NLOS "
                           "capture (no 'data' dataset)")
    except BaseException:
        f.close()
        raise


def _matlab_format(fields: dict, source: str) -> str:
    """The format of a MATLAB file's variables."""
    if "meas" in fields:
        return "MAT_FK"
    if "dataset" in fields:
        return "MAT_PHASOR_FIELDS"
    if "NLOSDATA" in fields:
        return "MAT_CONVNLOS"
    if "sig_in" in fields:
        return "MAT_WU2021"
    if "sig" in fields:
        return "MAT_XIAO18M"
    if "rect_data" in fields:
        if "SPAD_index" in fields or "sampling_spacing" in fields:
            return "MAT_PHASOR_FIELD_DIFFRACTION"
        if "width" in fields:
            return "MAT_LCT"
        raise CaptureError(f"{source} holds rect_data but neither 'width' (the light-cone "
                           "transform release) nor 'SPAD_index' and 'sampling_spacing' (Liu et "
                           "al. 2020); the file is not a complete capture of either")
    raise CaptureError(f"{source} is a MATLAB file with neither 'meas' (Stanford f-k), "
                       "'rect_data' (light-cone transform release, Liu et al. 2020), 'dataset' "
                       "(Liu et al. 2019), 'NLOSDATA' (Ahn et al. 2019), 'sig_in' (Wu et al. "
                       "2021) nor 'sig' (Xiao et al.); it is not a capture zpnlos-cl knows")


def _read_matlab(name: str, fields: dict, source: str, handle, **flags):
    if name == "MAT_FK":
        from .stanford import read_meas

        tof = flags["tof"]
        return read_meas(fields, source, handle, wall_size=flags["wall_size"],
                         bin_width=flags["bin_width"],
                         tof=None if tof is None else _tof_fields(tof),
                         rectified=flags["rectified"])
    if name == "MAT_LCT":
        from .lct import read_lct

        return read_lct(fields, source, handle, bin_width=flags["bin_width"])
    if name in MEASURED:
        module, function = MEASURED[name]
        read = getattr(import_module(f".{module}", __name__), function)
        extra = {k: flags[k] for k in TAKES.get(name, ())}
        return read(fields, source, handle, **extra)
    from .liu import read_diffraction, read_phasor_fields

    read = read_phasor_fields if name == "MAT_PHASOR_FIELDS" else read_diffraction
    return read(fields, source, handle)


def read_capture(path, **geometry):
    """The capture of any supported file (:func:`open_capture`'s ``capture``)."""
    return open_capture(path, **geometry).capture


def _refuse_flags(given: dict, name: str, source: str) -> None:
    """CaptureError for reading flags the format ``name`` does not take."""
    wrong = [k for k in given if k not in TAKES.get(name, ())]
    if wrong:
        flags = ", ".join(READ_FLAGS[k] for k in wrong)
        users = {"wall_size": "Stanford f-k and Xiao et al.", "tof": "Stanford f-k",
                 "rectified": "Stanford f-k",
                 "bin_width": "Stanford f-k, light-cone transform and Xiao et al."}
        raise CaptureError(f"{source} stores its own geometry; {flags} is only for "
                           f"{users[wrong[0]]} files, leave it out")


def _tof_fields(tof) -> dict:
    from . import matlab

    tof = _check_path(tof)
    try:
        readable = matlab.is_matlab(tof)
    except OSError as error:
        raise CaptureError(f"cannot read --tof {tof}: {first_line(error)}") from error
    if not readable:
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
