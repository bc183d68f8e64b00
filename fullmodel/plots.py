"""Figures of a static solution: pressure, film thickness and film fraction on the unwrapped pads."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_fields(result, out_dir: str | Path) -> list[Path]:
    """Write pressure.png, film_thickness.png and film_fraction.png into ``out_dir``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    films, grids = result.equilibrium.films, [f.grid for f in result.bearing.films]
    specs = [("pressure", "pressure [MPa]", lambda s: s.pressure_Pa / 1e6, "viridis"),
             ("film_thickness", "film thickness [um]", lambda s: s.film_thickness_m * 1e6, "magma"),
             ("film_fraction", "film fraction [-]", lambda s: s.film_fraction, "Blues")]
    paths = []
    for name, label, get, cmap in specs:
        fig, ax = plt.subplots(figsize=(10, 3.2), constrained_layout=True)
        vals = [get(s) for s in films]
        lo, hi = min(v.min() for v in vals), max(v.max() for v in vals)
        for g, v in zip(grids, vals):
            th = np.degrees(np.unwrap(g.theta_faces))
            mesh = ax.pcolormesh(th, g.z_faces * 1e3, v.T, cmap=cmap, vmin=lo, vmax=hi, shading="flat")
        fig.colorbar(mesh, ax=ax, label=label)
        ax.set_xlabel("theta from +x, counter-clockwise = rotation [deg]")
        ax.set_ylabel("z [mm]")
        ax.set_title(f"{label.split(' [')[0]}: {result.speed_rpm:g} rpm, load "
                     f"{np.hypot(*result.load_N):.0f} N, eps = {result.eccentricity_ratio:.3f}")
        path = out / f"{name}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths
