"""The paper's metric on volumes (or planes) of the same grid: the root-mean-square error of the
volumes each normalised to its own maximum (lenses differ in overall gain: a ±1 zone plate has no
1/R), on [0, 1]. One definition, below every layer that measures with it: the planner's ``asm``
guard (:mod:`zpnlos_cl.pipeline.choices`) and the comparisons of :mod:`zpnlos_cl.analysis.metrics`.
"""

from __future__ import annotations

import numpy as np


def normalised(volume: np.ndarray) -> np.ndarray:
    """``volume / max(volume)`` in float64 (all zeros stay zeros)."""
    volume = np.asarray(volume, dtype=np.float64)
    peak = float(np.max(volume)) if volume.size else 0.0
    return volume / peak if peak > 0 else np.zeros_like(volume)


def rmse(volume: np.ndarray, reference: np.ndarray) -> float:
    """Root-mean-square error of the max-normalised volumes (paper Table 1's metric, on [0, 1])."""
    return float(np.sqrt(np.mean((normalised(volume) - normalised(reference)) ** 2)))
