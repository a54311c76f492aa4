"""zpnlos-cl: non-line-of-sight imaging with Phasor Fields and zone-plate virtual lenses on OpenCL.

Data flows one way, and the subpackages follow it:

    capture/   the capture (one laser, confocal, several lasers), H read lazily, clean-up
    io/        capture formats in, reconstruction files out
    volume/    the voxel grid and the depth planes
    physics/   frequencies, lenses, kernel storage, limits, sampling, plane geometry
    backends/  NumPy (the float64 reference) and OpenCL (lenses on the device, FFTs)
    pipeline/  options, set-up, reconstruct()
    synth/     point reflectors, scenes, the transient renderer
    analysis/  metrics and figures
    apps/      the zpnlos command and batches on Dask

>>> from zpnlos_cl import point_capture, reconstruct
>>> capture = point_capture([(0.1, -0.05, 0.5)])
>>> recon = reconstruct(capture, lens="bzp", storage="fly")     # OpenCL, default device
>>> recon.volume.shape, recon.device, recon.timings["total"]
"""

from .analysis.metrics import correlation, peak_position, plane_rmse, psnr, rmse
from .apps.batch.run import run_batch  # dask is imported only when a batch runs
from .apps.batch.summary import BatchRow, BatchSummary
from .backends import BACKENDS
from .budget import parse_size
from .capture.cleanup import clean
from .capture.model import Capture, CaptureGeometry, MultiLaserCapture, wall_axis
from .capture.sequence import CaptureSequence
from .errors import CaptureError, DeviceError, OptionError, ZpnlosError, ZpnlosWarning
from .io.formats import CaptureFile, open_capture, read_capture
from .io.formats.tal import write_capture
from .io.reconstructions import ReconstructionFile, read_reconstruction, write_reconstruction
from .physics.lenses import LENS_NAMES, Lens, matched_window
from .physics.storage import KERNEL_STORAGES, STORAGES
from .pipeline.options import Options
from .pipeline.reconstruct import reconstruct
from .pipeline.reconstructor import Reconstructor
from .pipeline.result import Reconstruction
from .pipeline.setup import setup
from .synth.points import point_capture
from .synth.rendering import render
from .synth.scenes import SCENE_NAMES, Scene, depth_from_info, points_scene, scene
from .version import package_version
from .volume.depths import depth_planes
from .volume.grid import VolumeGrid

__version__ = package_version()

__all__ = [
    "BACKENDS", "BatchRow", "BatchSummary", "Capture", "CaptureError", "CaptureFile",
    "CaptureGeometry", "CaptureSequence", "Options", "Reconstructor",
    "DeviceError", "KERNEL_STORAGES", "LENS_NAMES", "Lens", "MultiLaserCapture", "OptionError",
    "Reconstruction", "ReconstructionFile", "SCENE_NAMES", "STORAGES", "Scene", "VolumeGrid",
    "ZpnlosError", "ZpnlosWarning", "clean", "correlation", "depth_from_info", "depth_planes",
    "matched_window", "open_capture", "parse_size", "peak_position", "plane_rmse",
    "point_capture", "points_scene", "psnr", "read_capture", "read_reconstruction",
    "reconstruct", "render", "rmse", "run_batch", "scene", "setup", "wall_axis",
    "write_capture", "write_reconstruction",
]
