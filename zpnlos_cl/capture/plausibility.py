"""Is a capture's geometry in metres? Bin widths and wall sizes far outside what any NLOS
system has are a unit taken for another (seconds or picoseconds for metres of path,
centimetres for metres), and each is refused in one line naming the likely mix-up.

Bounds (metres of optical path): a bin of 1 µm to 1 m (3.3 fs to 3.3 ns of light travel), a
relay wall 1 cm to 100 m across, a bin at most 50 wall spacings (a centimetre value read as
metres makes it about 100 times the usual 0.1 to 3).
"""

from __future__ import annotations

from ..errors import CaptureError
from ..units import SPEED_OF_LIGHT

BIN_RANGE_M = (1e-6, 1.0)
WALL_RANGE_M = (0.01, 100.0)
MAX_BIN_PER_SPACING = 50.0


def check_bin_width(delta_t: float, source: str = "", name: str = "the bin width") -> None:
    """CaptureError when ``delta_t`` (metres of path) is no detector's bin."""
    where = f"{source}: " if source else ""
    low, high = BIN_RANGE_M
    if delta_t < low:
        raise CaptureError(
            f"{where}{name} is {delta_t:.3g} m of path, shorter than any detector's bin; it looks "
            f"like seconds taken for metres ({delta_t:.3g} s is {delta_t * SPEED_OF_LIGHT:.3g} m "
            "of path): give metres of path, or a time such as 32ps")
    if delta_t > high:
        raise CaptureError(
            f"{where}{name} is {delta_t:.3g} m of path (a {delta_t / SPEED_OF_LIGHT * 1e9:.3g} ns "
            "bin), longer than any NLOS detector's; it looks like picoseconds or millimetres "
            f"taken for metres ({delta_t:.3g} ps is {delta_t * 1e-12 * SPEED_OF_LIGHT:.3g} m): "
            "give metres of path, or a time such as 32ps")


def check_wall(extent: float, spacing: float, delta_t: float, source: str = "") -> None:
    """CaptureError when a wall ``extent`` metres across, sampled every ``spacing`` metres, with
    bins of ``delta_t`` metres cannot all be metres."""
    where = f"{source}: " if source else ""
    low, high = WALL_RANGE_M
    if extent < low:
        raise CaptureError(
            f"{where}the relay wall is {extent * 1000:.3g} mm across, smaller than any NLOS relay "
            "wall; its positions or size look like another unit taken for metres (kilometres, or "
            "a spacing given as the size): give metres")
    if extent > high:
        raise CaptureError(
            f"{where}the relay wall is {extent:.4g} m across; it looks like centimetres or "
            f"millimetres taken for metres ({extent:.4g} cm is {extent / 100:.4g} m): give metres")
    if spacing > 0 and delta_t / spacing > MAX_BIN_PER_SPACING:
        raise CaptureError(
            f"{where}the bin width ({delta_t:.3g} m) is {delta_t / spacing:.0f} times the wall "
            f"spacing ({spacing:.3g} m); one of them looks like another unit taken for metres "
            "(centimetres?): give both in metres")
