"""The gallery's S_eff maps and table: ``python -m seff_gym.gallery.maps [--out docs/gallery]``.

For each gallery satellite: an equal-area sky map of S_eff over every flow direction
(Lambert's cylindrical projection: azimuth across, ``sin(elevation)`` up, body axes, so
equal map areas are equal solid angles) and its achievable range
(:func:`~seff_gym.engine.area_range.achievable_area_range`). Writes ``<name>.png`` per
satellite and ``gallery.md``, the table the docs page shows. Needs the ``[mesh]`` extra.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

import numpy as np

from seff_gym.gallery import GALLERY, gallery_satellite

__all__ = ["equal_area_grid", "gallery_rows", "markdown", "sky_map", "main"]

TABLE_COLUMNS = ("satellite", "faces", "mass_kg", "S_min_cm2", "S_max_cm2", "ratio")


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
        "| satellite | faces | mass [kg] | S_min [cm^2] | S_max [cm^2] | S_max / S_min |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| `{r['satellite']}` | {r['faces']} | {r['mass_kg']:.1f} | {r['S_min_cm2']:.2f} | "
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
    tmp = path.with_name(path.name + ".tmp")
    fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    """Write the maps and ``gallery.md`` into ``--out``."""
    parser = argparse.ArgumentParser(
        prog="python -m seff_gym.gallery.maps", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--out", type=Path, default=Path("docs/gallery"), help="folder (default docs/gallery)"
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name in GALLERY:
        sky_map(name, args.out / f"{name}.png")
    table = args.out / "gallery.md"
    tmp = table.with_name(table.name + ".tmp")
    tmp.write_text(markdown(gallery_rows()))
    os.replace(tmp, table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
