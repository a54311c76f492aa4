"""The OpenCL renderer: three-bounce transport accumulated on the device in float32
(``kernels_cl/render_transient.cl``), a launch of about EVALS_PER_LAUNCH sample × wall-point
evaluations at a time, LANES wall points per work item.
"""

from __future__ import annotations

import numpy as np

from .. import LitSamples

EVALS_PER_LAUNCH = 2**27  # sample × wall-point evaluations per kernel launch (about 0.5 s on CPU)
LANES = 8  # wall points per work item (kernels_cl/render_transient.cl)


class OpenCLRenderer:
    """Transient rendering on one OpenCL device."""

    name = "opencl"

    def __init__(self, device):
        self.device = device
        self.device_name = device.name

    def transient(self, lit: LitSamples, sensor_x: np.ndarray, sensor_y: np.ndarray,
                  confocal: bool, delta_t: float, n_bins: int, t_start: float = 0.0,
                  progress=None) -> np.ndarray:
        """The transient H ``[t, y, x]`` (float32, float32 sums) of the lit samples (axes,
        ``delta_t`` and ``t_start`` in metres); ``progress`` gets the samples finished at each
        launch."""
        device = self.device
        sample4 = np.concatenate([lit.points, lit.laser_path[:, None]], axis=1).astype(np.float32)
        normal4 = np.concatenate([lit.normals, lit.laser_factor[:, None]], 1).astype(np.float32)
        n_wall = len(sensor_x) * len(sensor_y)
        n_pad = -(-n_wall // LANES) * LANES
        wall = [np.resize(a.ravel().astype(np.float32), n_pad)
                for a in np.meshgrid(sensor_x, sensor_y)]
        program = device.program("render_transient")
        hist = device.to_device(np.zeros((n_bins, n_pad), np.float32))
        sample_dev, normal_dev = device.to_device(sample4), device.to_device(normal4)
        x_dev, y_dev = device.to_device(wall[0]), device.to_device(wall[1])
        step = max(1, EVALS_PER_LAUNCH // n_pad)
        for first in range(0, len(sample4), step):
            count = min(step, len(sample4) - first)
            program.render_transient(n_pad // LANES, hist=hist, sample=sample_dev,
                                     normal=normal_dev, wall_x=x_dev, wall_y=y_dev, first=first,
                                     count=count, n_pad=n_pad, t_start=t_start,
                                     inv_dt=1.0 / delta_t, n_bins=n_bins,
                                     confocal=int(confocal))
            device.queue.finish()
            if progress is not None:
                progress(count)
        return hist.get()[:, :n_wall].reshape(n_bins, len(sensor_y), len(sensor_x))
