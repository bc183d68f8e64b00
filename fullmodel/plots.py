"""Figures of a static solution: pressure, film thickness, film fraction (and, for a thermal
solve, film and pad temperatures, deformation, the pad mid-line profiles and, for a layered
film, the temperature across the film) on the unwrapped pads."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tpjb.io import check_output_dir, save_figure

DIVERGING = "coolwarm"  # the map of a signed field that changes sign (``colour_scale``)


def plot_fields(result, out_dir: str | Path) -> list[Path]:
    """Write pressure.png, film_thickness.png and film_fraction.png (and the thermal ones)
    into ``out_dir``."""
    out = check_output_dir(out_dir, "plot")
    paths = [save_figure(fig, out / f"{name}.png", "plot", dpi=120)
             for name, fig, _ in field_figures(result)]
    if result.coupled is not None and result.coupled.heat is not None:
        paths.append(save_figure(_midlines(result), out / "midlines.png", "plot", dpi=120))
        if result.coupled.heat.pads[0].layers_C is not None:
            paths.append(save_figure(_cross_film(result), out / "cross_film.png", "plot", dpi=120))
    return paths


def cross_film_sections(result) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per pad of a layered film (``[thermal] film_profile = "layers"``), its mid-plane section:
    theta cell edges [deg], eta layer edges (0 journal, 1 pad) and the layer temperatures
    (n_theta, L) [C], the mean of the two cell rows by the mid-plane when n_z is even."""
    out = []
    for f, p in zip(result.bearing.films, result.coupled.heat.pads):
        g, T = f.grid, p.layers_C
        j = g.n_z // 2
        rows = [j - 1, j] if g.n_z % 2 == 0 else [j]
        out.append((np.degrees(np.unwrap(g.theta_faces)), np.linspace(0.0, 1.0, T.shape[2] + 1),
                    T[:, rows].mean(axis=1)))
    return out


def _cross_film(result):
    """The temperature across the film along each pad's mid-plane, one colour scale."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize

    sections = cross_film_sections(result)
    norm = Normalize(min(T.min() for *_, T in sections), max(T.max() for *_, T in sections))
    fig, ax = plt.subplots(figsize=(10, 3.2), constrained_layout=True)
    for th, eta, T in sections:
        mesh = ax.pcolormesh(th, eta, T.T, cmap="inferno", norm=norm, shading="flat")
    fig.colorbar(mesh, ax=ax, label="temperature [C]")
    ax.set_xlabel("theta from +x, counter-clockwise = rotation [deg]")
    ax.set_ylabel("across the film\n(0 journal, 1 pad)")
    ax.set_title(f"temperature across the film, mid-plane: {result.speed_rpm:g} rpm, max pad "
                 f"temperature {result.max_pad_temperature_C:.1f} C")
    return fig


def field_figures(result):
    """(name, figure, one mesh per pad) of every field plot. All pads of a field share one
    colour scale, so equal values have equal colours on every pad; the film fraction's is
    fixed at [0, 1]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    films, grids = result.equilibrium.films, [f.grid for f in result.bearing.films]
    # (name, colour-bar label, per-pad values, sequential map, whether zero is meaningful):
    # a field whose zero means something (ambient pressure, no deformation) is drawn
    # diverging about zero where it changes sign (``colour_scale``)
    specs = [("pressure", "pressure [MPa]", [s.pressure_Pa / 1e6 for s in films], "viridis",
              True),
             ("film_thickness", "film thickness [um]", [s.film_thickness_m * 1e6 for s in films],
              "magma", False),
             ("film_fraction", "film fraction [-]", [s.film_fraction for s in films], "Blues",
              False)]
    heat = None if result.coupled is None else result.coupled.heat
    if heat is not None:
        specs += [("film_temperature", "film temperature [C]", [p.film_C for p in heat.pads],
                   "inferno", False),
                  ("pad_temperature", "pad face temperature [C]", [p.pad_face_C for p in heat.pads],
                   "inferno", False)]
    if result.coupled is not None and result.coupled.deformation_m is not None:
        # one-signed: blue the thinner film, red the thicker one, as on the diverging map
        specs.append(("deformation", "film thickness change [um]",
                      [d.reshape(g.n_theta, g.n_z) * 1e6
                       for d, g in zip(result.coupled.deformation_m, grids)], None, True))
    for name, label, vals, cmap, signed in specs:
        lo, hi = (0.0, 1.0) if name == "film_fraction" else (
            min(v.min() for v in vals), max(v.max() for v in vals))
        if hi - lo <= 1e-12 * max(abs(lo), abs(hi)):
            # a uniform field: a narrow band around it (a zero-width scale has no colours)
            d = 1e-3 * max(abs(lo), 1.0)
            lo, hi = lo - d, hi + d
        cmap, norm = colour_scale(lo, hi, cmap, signed)
        fig, ax = plt.subplots(figsize=(10, 3.2), constrained_layout=True)
        meshes = [ax.pcolormesh(np.degrees(np.unwrap(g.theta_faces)), g.z_faces * 1e3, v.T,
                                cmap=cmap, norm=norm, shading="flat")
                  for g, v in zip(grids, vals)]
        fig.colorbar(meshes[-1], ax=ax, label=label)
        ax.set_xlabel("theta from +x, counter-clockwise = rotation [deg]")
        ax.set_ylabel("z [mm]")
        ax.set_title(f"{label.split(' [')[0]}: {result.speed_rpm:g} rpm, load "
                     f"{np.hypot(*result.load_N):.0f} N, eps = {result.eccentricity_ratio:.3f}")
        yield name, fig, meshes


def colour_scale(lo: float, hi: float, cmap: str | None, signed: bool):
    """(colour map, norm) of a field over [lo, hi]. A signed field (``signed``: its zero means
    something) that changes sign is drawn on a diverging map centred at zero, so the neutral
    colour is zero and equal magnitudes have equal depth; any other field on a sequential map
    over its range (a diverging map over one-signed data would put a false zero at the centre).
    ``cmap`` None: a one-signed signed field is blue below zero (deepest the most negative),
    red above, the two halves of the diverging map."""
    from matplotlib.colors import Normalize

    if signed and lo < 0.0 < hi:
        m = max(-lo, hi)
        return DIVERGING, Normalize(-m, m)
    if cmap is None:
        cmap = "Blues_r" if hi <= 0.0 else "Reds"
    return cmap, Normalize(lo, hi)


def _midlines(result):
    """Film thickness, pressure and temperatures along the pad mid-lines (seed Figs 7.30-7.32)."""
    import matplotlib.pyplot as plt

    grids, heat = [f.grid for f in result.bearing.films], result.coupled.heat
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
    return fig
