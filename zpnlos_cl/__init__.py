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

import importlib

from .errors import CaptureError, DeviceError, OptionError, ZpnlosError, ZpnlosWarning
from .version import package_version

# the public names and the module each comes from, imported when first used (PEP 562): the
# command line imports only what its command needs (start-up time)
_SOURCES = {
    "analysis.metrics": "correlation peak_position plane_rmse psnr rmse",
    "apps.batch.run": "run_batch",
    "apps.batch.summary": "BatchRow BatchSummary",
    "backends": "BACKENDS",
    "budget": "parse_size",
    "capture.cleanup": "clean",
    "capture.model": "Capture CaptureGeometry MultiLaserCapture wall_axis",
    "capture.sequence": "CaptureSequence",
    "io.formats": "CaptureFile open_capture read_capture",
    "io.formats.tal": "write_capture",
    "io.reconstructions": "ReconstructionFile read_reconstruction write_reconstruction",
    "physics.lenses": "LENS_NAMES Lens matched_window",
    "physics.storage": "KERNEL_STORAGES STORAGES",
    "pipeline.options": "Options",
    "pipeline.reconstruct": "reconstruct",
    "pipeline.reconstructor": "Reconstructor",
    "pipeline.result": "Reconstruction",
    "pipeline.preparation": "setup",
    "synth.points": "point_capture",
    "synth.rendering": "render",
    "synth.scenes": "SCENE_NAMES Scene depth_from_info points_scene scene",
    "volume.depths": "depth_planes",
    "volume.grid": "VolumeGrid",
}
_WHERE = {name: module for module, names in _SOURCES.items() for name in names.split()}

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


def __getattr__(name: str):
    """A public name, imported from its module on first use (``_SOURCES``)."""
    if name == "__version__":  # read from the metadata when first asked for (zpnlos_cl.version)
        return package_version()
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | {"__version__"})
