"""zpnlos-cl: non-line-of-sight imaging with Phasor Fields and zone-plate virtual lenses on OpenCL.

Data flows one way: capture -> phasor field -> propagation with a lens -> volume -> metrics.

>>> from zpnlos_cl import point_capture, reconstruct
>>> capture = point_capture([(0.1, -0.05, 0.5)])
>>> recon = reconstruct(capture, lens="bzp", storage="fly")     # OpenCL, default device
>>> recon.volume.shape, recon.device, recon.timings["total"]
"""

from .captures import Capture, MultiLaserCapture, wall_axis
from .errors import CaptureError, DeviceError, OptionError, ZpnlosError, ZpnlosWarning
from .lenses import LENS_NAMES, Lens, matched_window
from .metrics import correlation, peak_position, plane_rmse, psnr, rmse
from .storage import KERNEL_STORAGES, STORAGES
from .budget import parse_size
from .reconstruction import BACKENDS, Reconstruction, reconstruct, setup
from .scenes import point_capture
from .volumes import VolumeGrid, depth_planes

__version__ = "0.1.0"

__all__ = [
    "BACKENDS", "KERNEL_STORAGES", "LENS_NAMES", "STORAGES", "Capture", "CaptureError", "MultiLaserCapture", "DeviceError", "Lens",
    "OptionError", "Reconstruction", "VolumeGrid", "ZpnlosError", "ZpnlosWarning", "correlation",
    "depth_planes",
    "matched_window", "parse_size", "peak_position", "plane_rmse", "point_capture", "psnr",
    "reconstruct", "rmse", "setup", "wall_axis",
]

# Capture files, scenes and the transient renderer (issue 3).
from .capture_files import (ReconstructionFile, read_capture, read_reconstruction, write_capture,
                            write_reconstruction)
from .cleanup import clean
from .formats import CaptureFile, open_capture
from .rendering import render
from .scenes import SCENE_NAMES, Scene, depth_from_info, points_scene, scene

__all__ += [
    "CaptureFile", "clean", "open_capture", "ReconstructionFile", "SCENE_NAMES", "Scene", "depth_from_info", "points_scene", "read_capture",
    "read_reconstruction", "render", "scene", "write_capture", "write_reconstruction",
]

# Many captures on a Dask cluster (issue 11); dask is imported only when a batch runs.
from .batch import BatchRow, BatchSummary, run_batch

__all__ += ["BatchRow", "BatchSummary", "run_batch"]
