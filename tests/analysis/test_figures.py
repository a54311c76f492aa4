"""Figures read back as pixels: a bright object is drawn where the volume has it, the rest of
each panel is background, and the depth panel colours only the object's pixels."""

import numpy as np

from figure_pixels import image_boxes, region
from zpnlos_cl.analysis.figures import show_volume


def test_volume_figure_shows_the_object_where_it_is_and_its_depth_only_there(tmp_path):
    """A bright block at one depth over noise (up to 0.25 of its value) and isolated bright
    spikes: the maximum projection and the shown plane are bright over the block and dark far
    from it; the depth panel shows the block's depth in its colour scale over the block and no
    depth at all (a neutral colour) for the noise and the spikes."""
    import matplotlib
    import matplotlib.image

    rng = np.random.default_rng(3)
    x, y = np.linspace(-0.8, 0.8, 32), np.linspace(-0.6, 0.6, 24)
    z = np.linspace(0.5, 1.5, 6)
    volume = rng.uniform(0, 0.25, (len(z), len(y), len(x))).astype(np.float32)
    block = (slice(3, 4), slice(14, 22), slice(18, 28))  # plane z = 1.1 m, x > 0, y > 0
    volume[block] = 1.0
    for iy, ix, plane in ((3, 3, 0), (20, 4, 5), (4, 12, 5), (12, 8, 0)):  # isolated, far away
        volume[plane, iy, ix] = 0.6
    path = tmp_path / "volume.png"
    assert show_volume(volume, x, y, z, path, title="a block at 1.1 m") == 3
    rgb = matplotlib.image.imread(path)
    boxes = image_boxes(rgb)
    assert len(boxes) == 3, f"expected three filled image panels, found {boxes}"
    block_x, block_y = (x[18], x[27]), (y[14], y[21])
    far_x, far_y = (x[1], x[12]), (y[1], y[10])  # the bottom-left: noise and two spikes only
    for box in boxes[:2]:  # maximum projection, plane z = 1.1 m: viridis, yellow at the top
        bright = region(rgb, box, x, y, block_x, block_y)
        assert np.all(bright[:, 0] > 0.8) and np.all(bright[:, 1] > 0.75) and np.all(
            bright[:, 2] < 0.4), "the block is not drawn bright where it is"
        far = region(rgb, box, x, y, far_x, far_y)
        assert np.median(far[:, 1]) < 0.45 and np.median(far[:, 0]) < 0.4, \
            "the region far from the block is not background"
    depth_box = boxes[2]
    expected = matplotlib.colormaps["turbo"]((z[3] - z[0]) / (z[-1] - z[0]))[:3]
    shown = region(rgb, depth_box, x, y, block_x, block_y)
    assert np.abs(shown - expected).max() < 0.1, "the block's depth is not shown in its colour"
    far = region(rgb, depth_box, x, y, far_x, far_y, inset=0.0)
    spread = far.max(axis=1) - far.min(axis=1)
    assert spread.max() < 0.03, "noise or isolated spikes far from the block are given a depth"
