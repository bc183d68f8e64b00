"""Figures of a static solution: pressure, film thickness, film fraction (and, for a thermal
solve, film and pad temperatures, deformation and the pad mid-line profiles) on the unwrapped
pads."""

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
    specs = [("pressure", "pressure [MPa]", [s.pressure_Pa / 1e6 for s in films], "viridis"),
             ("film_thickness", "film thickness [um]", [s.film_thickness_m * 1e6 for s in films],
              "magma"),
             ("film_fraction", "film fraction [-]", [s.film_fraction for s in films], "Blues")]
    heat = None if result.coupled is None else result.coupled.heat
    if heat is not None:
        specs += [("film_temperature", "film temperature [C]", [p.film_C for p in heat.pads],
                   "inferno"),
                  ("pad_temperature", "pad face temperature [C]", [p.pad_face_C for p in heat.pads],
                   "inferno")]
    if result.coupled is not None and result.coupled.deformation_m is not None:
        specs.append(("deformation", "film thickness change [um]",
                      [d.reshape(g.n_theta, g.n_z) * 1e6
                       for d, g in zip(result.coupled.deformation_m, grids)], "coolwarm"))
    paths = []
    for name, label, vals, cmap in specs:
        fig, ax = plt.subplots(figsize=(10, 3.2), constrained_layout=True)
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
    if heat is not None:
        paths.append(_midlines(result, grids, heat, out, plt))
    return paths


def _midlines(result, grids, heat, out, plt) -> Path:
    """Film thickness, pressure and temperatures along the pad mid-lines (seed Figs 7.30-7.32)."""
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True, constrained_layout=True)
    for i, (g, s, p) in enumerate(zip(grids, result.equilibrium.films, heat.pads)):
        j = g.n_z // 2  # the cell row next to the mid-plane (average of the two when even)
        rows = [j - 1, j] if g.n_z % 2 == 0 else [j]
        th = np.degrees(np.unwrap(g.theta_c1))
        mid = lambda a: a[:, rows].mean(axis=1)  # noqa: E731
        lab = f"pad {i + 1}"
        axes[0].plot(th, mid(s.film_thickness_m) * 1e6, label=lab)
        axes[1].plot(th, mid(s.pressure_Pa) / 1e6, label=lab)
        line, = axes[2].plot(th, mid(p.film_C), label=f"film, {lab}")
        axes[2].plot(th, mid(p.pad_face_C), "--", color=line.get_color())
    axes[0].set_ylabel("film thickness [um]")
    axes[1].set_ylabel("pressure [MPa]")
    axes[2].set_ylabel("temperature [C]\n(solid: film, dashed: pad face)")
    axes[2].set_xlabel("theta from +x, counter-clockwise = rotation [deg]")
    axes[0].legend(ncol=5, fontsize=8)
    axes[0].set_title(f"mid-plane profiles ({result.physics}): {result.speed_rpm:g} rpm, "
                      f"max pad temperature {result.max_pad_temperature_C:.1f} C")
    path = out / "midlines.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
