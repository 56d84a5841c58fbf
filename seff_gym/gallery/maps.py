"""The gallery's docs page: ``python -m seff_gym.gallery.maps [--docs docs]``.

For each gallery satellite: an equal-area sky map of S_eff over every flow direction
(Lambert's cylindrical projection: azimuth across, ``sin(elevation)`` up, body axes, so
equal map areas are equal solid angles) and its achievable range
(:func:`~seff_gym.engine.area_range.achievable_area_range`). Writes
``<docs>/gallery/<name>.png`` per satellite and the page ``<docs>/gallery.md``, with the
model-based policies' scores from the committed ``results/gallery/<name>/summary.json``
(``seff-gym evaluate --satellite <name> --out results/gallery/<name> --no-plots``) where
they exist. Needs the ``[mesh]`` extra.
"""

from __future__ import annotations

import argparse
import io
from pathlib import Path
from typing import Any

import numpy as np

from seff_gym.gallery import GALLERY, gallery_satellite
from seff_gym.io import atomic_write_bytes, atomic_write_text

__all__ = [
    "RESULTS",
    "baseline_table",
    "equal_area_grid",
    "gallery_rows",
    "markdown",
    "page",
    "sky_map",
    "main",
]

RESULTS = Path(__file__).resolve().parents[2] / "results" / "gallery"
"""The committed scores of the gallery (one ``seff-gym evaluate --satellite`` folder each)."""

TABLE_COLUMNS = ("satellite", "faces", "engine", "mass_kg", "S_min_cm2", "S_max_cm2", "ratio")


def equal_area_grid(n_azimuth: int, n_height: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell centres of Lambert's cylindrical equal-area grid: azimuth [rad] (n_azimuth,),
    ``z = sin(elevation)`` (n_height,) and the unit directions (n_height, n_azimuth, 3)."""
    az = (np.arange(n_azimuth) + 0.5) / n_azimuth * 2.0 * np.pi - np.pi
    z = (np.arange(n_height) + 0.5) / n_height * 2.0 - 1.0
    r = np.sqrt(1.0 - z * z)
    dirs = np.stack(
        [
            r[:, None] * np.cos(az)[None, :],
            r[:, None] * np.sin(az)[None, :],
            np.broadcast_to(z[:, None], (n_height, n_azimuth)),
        ],
        axis=-1,
    )
    return az, z, dirs


def gallery_rows() -> list[dict[str, Any]]:
    """One row per gallery satellite: polygon count, mass, achievable S_eff range [cm^2]."""
    from seff_gym.engine.area_range import achievable_area_range

    rows = []
    for name in GALLERY:
        sat = gallery_satellite(name)
        lo, hi = achievable_area_range(sat)
        rows.append(
            {
                "satellite": name,
                "faces": sat.n_polygons,
                "engine": sat.engine,
                "mass_kg": sat.mass,
                "S_min_cm2": lo * 1e4,
                "S_max_cm2": hi * 1e4,
                "ratio": hi / lo,
            }
        )
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The table of :func:`gallery_rows` in Markdown."""
    lines = [
        "| satellite | faces | engine | mass [kg] | S_min [cm^2] | S_max [cm^2] | S_max / S_min |",
        "|---|---:|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| `{r['satellite']}` | {r['faces']} | {r['engine']} | {r['mass_kg']:.1f} | "
            f"{r['S_min_cm2']:.2f} | "
            f"{r['S_max_cm2']:.2f} | {r['ratio']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def sky_map(name: str, path: Path, n_azimuth: int = 240, n_height: int = 120) -> None:
    """Draw ``name``'s equal-area S_eff map into ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sat = gallery_satellite(name)
    az, z, dirs = equal_area_grid(n_azimuth, n_height)
    area = sat.effective_area(dirs.reshape(-1, 3)).reshape(n_height, n_azimuth) * 1e4
    fig, ax = plt.subplots(figsize=(7.0, 3.2), constrained_layout=True)
    mesh = ax.pcolormesh(np.degrees(az), z, area, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="S_eff [cm$^2$]")
    ax.set_xlabel("azimuth of the flow in body axes [deg] (0: +x_b, 90: +y_b)")
    ax.set_ylabel("sin(elevation) (+1: +z_b)")
    ax.set_xticks([-180, -90, 0, 90, 180])
    ax.set_title(f"{name}: S_eff over all flow directions (equal-area map)")
    png = io.BytesIO()
    fig.savefig(png, dpi=110, format="png")
    plt.close(fig)
    atomic_write_bytes(path, png.getvalue())


def baseline_table(results: Path = RESULTS) -> str:
    """RMS e_e [cm^2] (mean over the episodes) of each policy on each attitude id, per
    gallery satellite, from the committed summaries (empty when there are none)."""
    import json

    lines: list[str] = []
    for name in GALLERY:
        path = results / name / "summary.json"
        if not path.is_file():
            continue
        summary = json.loads(path.read_text(encoding="utf-8"))
        ids = [k for k in summary if k != "meta"]
        if not lines:
            short = [i.split("/")[-1] for i in ids]
            lines = [
                "| satellite | policy | " + " | ".join(short) + " |",
                "|---|---|" + "---:|" * len(ids),
            ]
        for policy in summary[ids[0]]:
            cells = [f"{summary[i][policy]['rms_e_e_cm2']['mean']:.1f}" for i in ids]
            lines.append(f"| `{name}` | {policy} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n" if lines else ""


def page(rows: list[dict[str, Any]]) -> str:
    """The docs page: what the gallery is, its table, and the maps."""
    from seff_gym.gallery import __doc__ as about

    shapes = about.split("\n\n")[2]  # the bullet list of the shapes
    parts = [
        "# Satellite gallery",
        "",
        "<!-- written by `python -m seff_gym.gallery.maps`; do not edit by hand -->",
        "",
        "Four satellites given as triangle meshes (OBJ) with their mass properties, in "
        "`seff_gym/gallery/` (regenerated by `python -m seff_gym.gallery.build`):",
        "",
        shapes,
        "",
        'Each is a satellite of every environment: `gym.make(id, satellite="12u-dish")`, and '
        "`seff-gym evaluate --satellite 12u-dish` scores the model-based policies on it. "
        "Two exact engines evaluate S_eff, self-shadowing included: the polygon engine "
        "(closed convex parts are its bodies, every other face a two-sided plate) and the "
        "mesh engine, whose cost grows with the silhouette's outline rather than with the "
        "face count. A mesh of more than 64 faces takes the mesh engine, in Python and in "
        "the environments' compiled step (the 12u-dish steps about 45 times faster on it: "
        "`seff-gym bench --only mesh-env`); the engines agree to rounding. Achievable "
        "ranges over all flow directions:",
        "",
        markdown(rows),
        "S_eff over every flow direction in body axes (equal-area maps: equal areas of the map "
        "are equal solid angles):",
        "",
    ]
    for r in rows:
        parts += [f"![{r['satellite']}](gallery/{r['satellite']}.png)", ""]
    table = baseline_table()
    if table:
        parts += [
            "## The baselines on each satellite",
            "",
            "RMS e_e [cm^2] of the model-based policies, from `seff-gym evaluate --satellite "
            "NAME --out results/gallery/NAME --no-plots` (the quick protocol: per id, the "
            "paper's initial attitude with a random reference in the satellite's range and "
            "8 random episodes; the committed folders hold every figure with its interval). "
            "The laws and MPPI run with their default settings, and every id keeps its "
            "torque limit (5 mN m per axis in the ideal tier, 1 mN m wheels in the flight "
            "tier) and 40 s episodes, all sized for the paper's 3 kg CubeSat; every "
            "reference is drawn in the satellite's own range. The larger satellites turn "
            "too slowly for that: on the 262 kg broadband-flat every policy stays within "
            "about 1 % of zero torque.",
            "",
            table,
        ]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    """Write the maps and the page into ``--docs``."""
    parser = argparse.ArgumentParser(
        prog="python -m seff_gym.gallery.maps", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--docs", type=Path, default=Path("docs"), help="docs folder (docs)")
    args = parser.parse_args(argv)
    for name in GALLERY:
        sky_map(name, args.docs / "gallery" / f"{name}.png")
    atomic_write_text(args.docs / "gallery.md", page(gallery_rows()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
