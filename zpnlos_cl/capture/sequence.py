"""A sequence of captures of one geometry: the frames of a video-rate scan (the f-k release's
interactive captures, ``meas(frame, y, x, t)``). Every frame is a :class:`Capture` of the same
wall, bins and laser; a frame's H is read from the file only when that frame is used.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable

from ..errors import CaptureError
from .model import Capture


@dataclass(frozen=True)
class CaptureSequence:
    """Frames of one capture geometry.

    Attributes:
        template: frame 0's :class:`Capture`; its wall, bins, laser, device positions and
            scene_info are every frame's.
        n_frames: number of frames.
        frame_H: ``k -> H`` of frame k (``[t, y, x]``, lazy), called when frame k is asked for.
    """

    template: Capture
    n_frames: int
    frame_H: Callable

    def __post_init__(self) -> None:
        if not isinstance(self.template, Capture):
            raise CaptureError("a capture sequence is made of Captures")
        if int(self.n_frames) < 1:
            raise CaptureError(f"a capture sequence needs at least one frame, got {self.n_frames}")
        object.__setattr__(self, "n_frames", int(self.n_frames))

    def __len__(self) -> int:
        return self.n_frames

    def __getitem__(self, k: int) -> Capture:
        return self.frame(k)

    def __iter__(self):
        return (self.frame(k) for k in range(self.n_frames))

    def frame(self, k: int) -> Capture:
        """Frame ``k`` (0-based) as a Capture; CaptureError naming the valid range otherwise."""
        if isinstance(k, bool) or int(k) != k or not 0 <= k < self.n_frames:
            raise CaptureError(f"frame {k} does not exist; this capture has frames 0 to "
                               f"{self.n_frames - 1}")
        k = int(k)
        info = dict(self.template.scene_info) | {"frame": k}
        return dataclasses.replace(self.template, H=self.frame_H(k), scene_info=info)

    @property
    def first(self) -> Capture:
        """Frame 0 (its geometry is every frame's)."""
        return self.frame(0)
