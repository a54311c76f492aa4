"""Experiment: the conjugate (twin) order of the real lenses under a pulse, on measured captures.

A real lens (bZP, sZP, FZP) is the ideal lens e^{iπM} plus its complex conjugate e^{−iπM}
(bZP: (2/π)(e^{iπM} + e^{−iπM}) and odd harmonics); a phase zone plate of b ≥ 2 bits has no
conjugate order (its orders are 1 + k·2^b). With the plane carrier e^{ikz} the conjugate order
propagates the path 2z − R instead of R (R the voxel's distance to a wall point, πM = k(R − z)),
so a pulse's time gating puts light from an object at distance d into the voxels where
2z − √(ρ² + z²) = d (ρ the lateral offset from the object): a bowl rising from each object, away
from it, that a single frequency (no gating) spreads as a defocused haze instead.

For each LCT scene (``/work/data/lct/data_*.mat``; ``--data``, :mod:`bench.core.lct_files`)
the plain reconstruction (the defaults: a pulse, the wall's return gated, depths from the
signal) with RSD, bZP, sZP and the 2-bit PZP, all on the capture's own lattice
(``sampling="native"``, so the volumes share their voxels), and for each lens against RSD's
volume (no conjugate order, the reference):

* ``ncc``: the correlation of the maximum projections along z;
* ``ghost``: the brightest value of the lens's max-normalised projection where RSD's is below
  DARK (0.2) of its peak — light where the reference sees nothing (RSD's own is DARK at most);
* ``ghost_at``: where that value is (x, y, and the depth of the brightest voxel there, metres);
* ``bowl_depth_m``: the depth the conjugate order predicts there for the object nearest to it
  in RSD's projection (:func:`bowl_depth`), beside the measured depth.

A synthetic control (two point reflectors on a 1 m wall of 64², confocal and not) shows what
the conjugate order does without an extended bright object. Writes ``twin_order.json``,
``twin_order.md`` and ``twin_order.png`` (S U's front and side views per lens).

    python -m bench.twin_order.run --out DIR [--scenes data_s_u ...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from bench.core import lct_files, provenance
from bench.core.common import log
from bench.real_captures.compare import ncc

DARK = 0.2  # of the reference projection's peak: where RSD sees nothing
LENSES: tuple[tuple[str, dict[str, int]], ...] = (
    ("rsd", {}), ("bzp", {}), ("szp", {}), ("pzp", {"bits": 2}))
POINTS = [(0.1, -0.05, 0.5), (-0.15, 0.1, 0.7)]


def projection(volume: np.ndarray) -> np.ndarray:
    """The maximum projection along z (``[z, y, x]`` volume), over its peak."""
    front = volume.max(axis=0)
    return front / front.max()


def ghost(front: np.ndarray, reference: np.ndarray) -> tuple[float, tuple[int, int]]:
    """The brightest value of ``front`` where ``reference`` is below DARK (both max-normalised
    projections), and its (row, column)."""
    masked = np.where(reference < DARK, front, 0.0)
    at = np.unravel_index(int(masked.argmax()), masked.shape)
    return float(masked[at]), (int(at[0]), int(at[1]))


def bowl_depth(distance: float, offset: float) -> float:
    """The depth z (m) where the conjugate order puts light from an object at ``distance`` (m,
    one way) seen at lateral ``offset`` ρ (m): the root of 2z − √(ρ² + z²) = distance with
    z ≥ distance (z = distance at ρ = 0)."""
    # 2z − d = √(ρ² + z²)  ⇒  3z² − 4dz + d² − ρ² = 0, the larger root
    return float((4 * distance + np.sqrt(16 * distance ** 2 - 12 * (distance ** 2 - offset ** 2)))
                 / 6)


def scene_record(path: Path) -> tuple[dict, dict]:
    """One scene's record, and its volumes by lens (for the figure)."""
    from zpnlos_cl import read_capture, reconstruct

    capture = read_capture(str(path))
    volumes: dict[str, np.ndarray] = {}
    for name, extra in LENSES:
        recon = reconstruct(capture, name, sampling="native", **extra)
        volumes[recon.lens.label] = recon.volume
    x, y, z = recon.x, recon.y, recon.z  # the same voxels for every lens (native lattice)
    reference = projection(volumes["RSD"])
    object_at = np.unravel_index(int(reference.argmax()), reference.shape)
    object_depth = float(z[int(volumes["RSD"][:, object_at[0], object_at[1]].argmax())])
    lenses: dict[str, dict] = {}
    for label, volume in volumes.items():
        front = projection(volume)
        value, (row, col) = ghost(front, reference)
        offset = float(np.hypot(x[col] - x[object_at[1]], y[row] - y[object_at[0]]))
        lenses[label] = {
            "ncc": ncc(front, reference), "ghost": value,
            "ghost_at": {"x_m": float(x[col]), "y_m": float(y[row]),
                         "z_m": float(z[int(volume[:, row, col].argmax())])},
            "bowl_depth_m": bowl_depth(object_depth, offset), "offset_m": offset}
        log(f"{path.stem} {label}: NCC {lenses[label]['ncc']:.2f} against RSD, ghost "
            f"{value:.2f} at z {lenses[label]['ghost_at']['z_m']:.3f} m (bowl "
            f"{lenses[label]['bowl_depth_m']:.3f} m)")
    record = {"scene": path.stem, "object_depth_m": object_depth,
              "object_at": {"x_m": float(x[object_at[1]]), "y_m": float(y[object_at[0]])},
              "lenses": lenses}
    return record, {"volumes": volumes, "grid": (x, y, z)}


def control() -> list[dict]:
    """The synthetic control: two point reflectors, the same lenses, against RSD."""
    from zpnlos_cl import point_capture, reconstruct

    rows = []
    for confocal in (False, True):
        capture = point_capture(POINTS, wall_points=64, confocal=confocal)
        fronts = {}
        for name, extra in LENSES:
            recon = reconstruct(capture, name, sampling="native", **extra)
            fronts[recon.lens.label] = projection(recon.volume)
        reference = fronts["RSD"]
        rows.append({"confocal": confocal, "lenses": {
            label: {"ncc": ncc(front, reference), "ghost": ghost(front, reference)[0]}
            for label, front in fronts.items()}})
    return rows


def figure(out: Path, name: str, shown: dict) -> None:
    """Front (max over z) and side (max over x) views of one scene per lens."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    volumes = shown["volumes"]
    x, y, z = shown["grid"]
    fig, axes = plt.subplots(2, len(volumes), figsize=(3.2 * len(volumes), 6.4))
    for column, (label, volume) in enumerate(volumes.items()):
        peak = volume.max()
        axes[0, column].imshow(volume.max(axis=0) / peak, origin="lower", vmin=0, vmax=1,
                               extent=(x[0], x[-1], y[0], y[-1]))
        axes[0, column].set_title(f"{label}: max over z")
        axes[0, column].set_xlabel("x (m)")
        axes[0, column].set_ylabel("y (m)")
        axes[1, column].imshow(volume.max(axis=2).T / peak, origin="lower", vmin=0, vmax=1,
                               aspect="auto", extent=(z[0], z[-1], y[0], y[-1]))
        axes[1, column].set_title(f"{label}: max over x")
        axes[1, column].set_xlabel("z (m)")
        axes[1, column].set_ylabel("y (m)")
    fig.suptitle(f"{name}: the plain reconstruction (a pulse), each lens on the wall's lattice")
    fig.tight_layout()
    fig.savefig(out / "twin_order.png", dpi=80)
    plt.close(fig)


def markdown(record: dict) -> str:
    labels = [label for label in record["scenes"][0]["lenses"] if label != "RSD"]
    lines = ["# The real lenses' conjugate order under a pulse", "",
             f"Against RSD on the capture's lattice: NCC of the maximum projections, and the "
             f"ghost (brightest value where RSD's projection is under {DARK:g} of its peak) "
             "with its depth beside the depth the conjugate order predicts there.", "",
             "| scene | " + " | ".join(f"{label} NCC | {label} ghost (z, bowl z)"
                                       for label in labels) + " |",
             "|---|" + "---:|---:|" * len(labels)]
    for scene in record["scenes"]:
        cells = []
        for label in labels:
            one = scene["lenses"][label]
            cells += [f"{one['ncc']:.2f}", f"{one['ghost']:.2f} ({one['ghost_at']['z_m']:.2f}, "
                                           f"{one['bowl_depth_m']:.2f} m)"]
        lines.append(f"| {scene['scene']} | " + " | ".join(cells) + " |")
    lines += ["", "Synthetic control (two point reflectors, 64² wall):", ""]
    for row in record["control"]:
        kind = "confocal" if row["confocal"] else "one laser"
        lines.append(f"- {kind}: " + ", ".join(
            f"{label} NCC {one['ncc']:.2f} ghost {one['ghost']:.2f}"
            for label, one in row["lenses"].items()))
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="results folder")
    lct_files.add_arguments(parser)
    args = parser.parse_args(argv)
    data, names = Path(args.data), lct_files.scene_names(args)
    from zpnlos_cl.backends.opencl.device import get_device

    began = provenance.begin(device=get_device().name)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scenes, shown = [], None
    for name in names:
        record, volumes = scene_record(data / f"{name}.mat")
        scenes.append(record)
        if shown is None or name == "data_s_u":
            shown = (name, volumes)
    record = {"dark": DARK, "scenes": scenes, "control": control()}
    provenance.write_json(out / "twin_order.json", record, began)
    (out / "twin_order.md").write_text(markdown(record))
    assert shown is not None, "at least one scene"
    figure(out, *shown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
