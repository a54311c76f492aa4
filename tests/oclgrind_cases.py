"""One tiny case of the project's kernels, run in this process on whatever device PYOPENCL_CTX
names (Oclgrind, for ``tests/backends/test_oclgrind.py``, which starts this script in a process of
its own with the simulator's ICD environment): ``python tests/oclgrind_cases.py CASE``.

Each case reconstructs (or renders) an 8² capture (9² where said) with 4 planes and reikna's
FFTs (scipy's where said) on the device and again on the NumPy backend, and prints one line
``CASE-RESULT {json}``: the device, the reikna snippets built into the computations
(``kernels_cl/*.mako``), and the largest difference of the two volumes (or captures) over the
largest value. Oclgrind itself reports each kernel it ran (``OCLGRIND_INST_COUNTS``) and every
error it found (``OCLGRIND_LOG``).

``--plant-out-of-bounds`` makes ``plane_magnitude`` write one element past its output first (the
test's check that an error report is caught).
"""

from __future__ import annotations

import importlib
import json
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # the checkout's zpnlos_cl first, as in the tests
    sys.path.insert(0, str(ROOT))

from zpnlos_cl import point_capture, reconstruct, render  # noqa: E402
from zpnlos_cl.backends.opencl import device as devices  # noqa: E402
from zpnlos_cl.backends.opencl.fft import graph  # noqa: E402

POINT = (0.05, -0.05, 0.4)
DEPTHS = dict(z_min=0.3, z_max=0.5, planes=4)
SPLIT_LIMIT = 1024  # bytes: the largest buffer of the split case's device
# the devices' positions, so that the device-path phase (apply_sensor_phase) runs
DEVICES = ((0.0, 0.3, -0.6), (0.0, -0.3, -0.6))

# case: (capture options, reconstruction options; None: a render instead); cycles=0 pins the
# paper's single frequency where a case is about one frequency's kernels
CASES = {
    "bzp-fly": ({}, dict(lens="bzp", storage="fly", cycles=0)),
    "rsd-spectral": ({}, dict(lens="rsd", storage="spectral", cycles=0)),
    # the same on a device of 1 KiB buffers: its bank (2 KiB) split with the planes
    "rsd-spectral-split": ({}, dict(lens="rsd", storage="spectral", cycles=0)),
    "rsd-asm": ({}, dict(lens="rsd", storage="asm", cycles=0)),
    "pzp2-spatial": ({}, dict(lens="pzp", bits=2, storage="spatial", cycles=0)),
    "pulse-device-dft": ({"devices": DEVICES}, dict(lens="rsd", storage="fly", cycles=2)),
    "confocal-pulse": ({"confocal": True}, dict(lens="rsd", storage="fly", cycles=2)),
    "confocal-pulse-spectral": ({"confocal": True},
                                dict(lens="bzp", storage="spectral", cycles=2)),
    # a real lens's spectral sum from kernel quadrants: scipy's FFT and DCT-I on the mapped
    # frames (a 9² wall: an FFT frame of even sides, 18², where 8² gives 15²)
    "confocal-pulse-quadrants": ({"confocal": True, "wall_points": 9},
                                 dict(lens="bzp", storage="fly", cycles=2, fft="scipy")),
    "bzp-fly-quadrants": ({"wall_points": 9}, dict(lens="bzp", storage="fly", cycles=0,
                                                   fft="scipy")),
    # the same sum four samples a work item (kernels_cl/quadrant_sum4.cl): a 12² wall's 24²
    # frames, rows of a multiple of 8
    "confocal-pulse-quadrants-by-four": ({"confocal": True, "wall_points": 12},
                                         dict(lens="bzp", storage="fly", cycles=2, fft="scipy")),
    # and eight (kernels_cl/quadrant_sum8.cl): a 16² wall's 32² frames, rows of a multiple of 16
    "confocal-pulse-quadrants-by-eight": ({"confocal": True, "wall_points": 16},
                                          dict(lens="bzp", storage="fly", cycles=2, fft="scipy")),
    "render": ({}, None),
    "lens-step": ({}, None),  # the stepped fly kernels (kernels_cl/lens_step.cl) on their own
}
STEP_FREQUENCIES = 11  # kernel frequencies of the lens-step case: two anchors and steps between


def record_snippets() -> list[str]:
    """The names of the ``.mako`` snippets built from now on (reikna fuses them into its FFT
    kernels, so Oclgrind reports those as ``kernel_fft``)."""
    built: list[str] = []
    original = graph.transformation

    def recording(name, parameters, **kwargs):
        built.append(name)
        return original(name, parameters, **kwargs)

    graph.transformation = recording
    return built


def plant_out_of_bounds() -> None:
    """Replace ``plane_magnitude.cl``'s kernel with a copy that writes one past the end."""
    original = devices.sources.kernel_source

    def planted(name: str, suffix: str = ".cl") -> str:
        text = original(name, suffix)
        if name == "plane_magnitude" and suffix == ".cl":
            text = text.replace("__kernel void plane_magnitude(",
                                "__kernel void plane_magnitude_ok(")
            text = (text + "\n__kernel void plane_magnitude(__global float *volume, "
                    "__global const float2 *frame, int p0, int valid, int ny, int nx, int fy, "
                    "int fx, int oy, int ox)\n{\n    int i = get_global_id(0);\n"
                    "    if (i < valid * ny * nx) volume[i + 1] = length(frame[0]);\n}\n")
        return text

    devices.sources.kernel_source = planted


def stepped_kernels() -> tuple[np.ndarray, np.ndarray]:
    """The lens-step case: the kernel frames of a batch of 2 planes (the second past the last,
    repeating it) of an 8² wall's 15² kernel in 16² frames, over STEP_FREQUENCIES frequencies of
    an even band, as the device steps them (``FlyStepper``: anchors and steps) and as
    ``zpnlos_cl.physics.pulse_sum`` does on the host: both complex64 ``(F, 2, 16, 16)``."""
    from zpnlos_cl import Lens
    from zpnlos_cl.backends.opencl.fly_step import FlyStepper
    from zpnlos_cl.physics.geometry import plane_geometry, sample_offsets
    from zpnlos_cl.physics.pulse_sum import stepped_rsd_kernels

    device = devices.get_device()
    geometry = plane_geometry((8, 8), (0.0625, 0.0625))
    band = 2.0 / 0.25 + np.arange(STEP_FREQUENCIES) * 0.37  # kernel frequencies 2f, 1/m
    z = 0.3
    zs = device.to_device(np.array([z], np.float32))
    stepper = FlyStepper(device, device, Lens("rsd"), geometry, zs, 1, 2, band, 0.37)
    output = device.empty((2,) + geometry.fft_shape, np.complex64)
    frames = []
    for f in range(len(band)):
        stepper(output, 0, f)
        frames.append(output.get())
    (cy, cx), (ky, kx) = geometry.centre, geometry.kernel_shape
    dy, dx = sample_offsets(np.arange(ky) - cy, np.arange(kx) - cx, geometry.spacing)
    host = np.zeros((len(band), 2) + geometry.fft_shape, np.complex64)
    host[:, :, :ky, :kx] = stepped_rsd_kernels(dy, dx, z, band)[:, None]
    return np.stack(frames), host


def run(case: str) -> dict:
    capture_options, options = CASES[case]
    bank_bytes = 0
    if case == "lens-step":
        device_side, host_side = stepped_kernels()
    elif options is None:
        scene = dict(wall_points=8, wall_size=0.5, bins_per_wavelength=4.0)
        device_side = render("point", **scene).H
        host_side = render("point", backend="numpy", **scene).H
    else:
        capture = point_capture([POINT], **(dict(wall_points=8, wall_size=0.5) | capture_options))
        if case == "pulse-device-dft":  # the DFT of H as the GPU runs it, not the host's BLAS
            module = importlib.import_module("zpnlos_cl.backends.opencl.phasor_field")
            module.dft_on_host = lambda device: False
        options = dict({"fft": "reikna"}, **options, **DEPTHS)
        host_side = reconstruct(capture, backend="numpy",
                                **{k: v for k, v in options.items() if k != "fft"}).volume
        if case == "rsd-spectral-split":
            devices.Device.max_allocation = property(lambda self: SPLIT_LIMIT)
        recon = reconstruct(capture, **options)
        device_side, bank_bytes = recon.volume, recon.bank_bytes
    scale = float(np.abs(host_side).max())
    return {"case": case, "device": devices.get_device().name,
            "bank_bytes": bank_bytes,
            "difference": float(np.abs(device_side - host_side).max()) / scale,
            "peak": float(np.abs(device_side).max()), "scale": scale}


def main(argv: list[str]) -> int:
    warnings.simplefilter("ignore")  # a 2-cycle pulse's band-limit warning is not the point
    snippets = record_snippets()
    if "--plant-out-of-bounds" in argv:
        plant_out_of_bounds()
    result = run(argv[1])
    result["snippets"] = sorted(set(snippets))
    print("CASE-RESULT " + json.dumps(result), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
