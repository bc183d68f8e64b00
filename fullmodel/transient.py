"""Transient of a bearing case (``[transient]``, ``[rotor_fraction]``): set-up, CSV, plots.

Builds the inputs of ``dynamics.simulate`` from a ``Case``: the start (cold: journal centred,
sumps at environment; static: the static solution), the supply-pressure schedule and the
imposed journal motion. With ``model.physics = "thd"`` or ``"tehd"`` a cold start is the
thermal transient instead (``thermal_transient``: solids from the supply temperature, films
quasi-static). Units SI; the plots show um, kPa, l/min and C.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError
from tpjb.fullmodel.film.motion import RotorFraction, Transient, orbit, schedule, simulate, step
from tpjb.fullmodel.film.supply import SumpNetwork
from tpjb.io import atomic_output, check_output_dir, save_figure
from .config import Case
from .static import build_bearing, solve_static


def simulate_case(case: Case, t_end: float | None = None, progress=None):
    """The case's transient: a ``dynamics.Transient``, or a
    ``thermal_transient.ThermalTransient`` for a cold start with thermal physics."""
    tr = case.transient
    if tr is None:
        raise ConfigError("config: missing section [transient]")
    if case.physics.physics in ("thd", "tehd") and tr.start == "cold":
        return _thermal(case, t_end, progress)
    motion = None
    if tr.journal == "orbit":
        motion = orbit(tr.orbit_center_m, tr.orbit_amplitude_m, tr.orbit_frequency_Hz)
    elif tr.journal == "step":
        motion = step(tr.step_from_m, tr.step_to_m, tr.step_time_s, tr.step_ramp_s)
    elif case.rotor is None:
        raise ConfigError("config: a free journal (transient.journal = 'free') needs "
                          "[rotor_fraction] mass_kg")
    rotor = case.rotor or RotorFraction(1.0)
    if case.physics.coupled and tr.start != "static":
        raise ConfigError("transient.start: must be 'static' with a flexible pivot and "
                          "model.physics = 'isothermal' (the films keep the static pivot "
                          "deflections)")
    bearing = build_bearing(case)
    applied = np.zeros(bearing.n_coords)
    applied[:2] = case.operating.load_N
    coords0 = sump0 = None
    if tr.start == "static":
        st = solve_static(case)
        bearing = st.bearing  # with the static solve's frozen thermal / elastic fields
        coords0 = st.equilibrium.coords.copy()
        sump0 = st.equilibrium.sump_state
        if motion is not None:
            coords0[:4] = motion(0.0)[0]
    network = None if case.supply is None else SumpNetwork(bearing, case.supply)
    p_supply = None if tr.supply_pressure_schedule is None else schedule(tr.supply_pressure_schedule)
    try:
        return simulate(bearing, rotor, applied, t_end or tr.t_end_s, network=network,
                        supply_pressure=p_supply, journal_motion=motion, coords0=coords0,
                        sump0=sump0, rtol=tr.rtol, max_step=tr.max_step_s, progress=progress,
                        max_time_s=tr.max_time_s, max_steps=tr.max_steps)
    except ValueError as e:
        raise ConfigError(str(e)) from None


def _thermal(case: Case, t_end, progress):
    """The cold-start thermal transient; the mechanical inputs of [transient] do not apply
    (the films are quasi-static)."""
    from .thermal_transient import MIN_STEP_S, simulate_thermal

    tr = case.transient
    for name, value in (("--t-end" if t_end is not None else "transient.t_end_s",
                         tr.t_end_s if t_end is None else t_end),
                        ("transient.initial_step_s", tr.initial_step_s),
                        ("transient.max_step_s", tr.max_step_s)):
        if not value >= MIN_STEP_S:
            raise ConfigError(f"{name}: must be >= {MIN_STEP_S:g} s in a thermal transient "
                              f"(start = 'cold'), got {value:g}")
    if tr.journal != "free":
        raise ConfigError(f"transient.journal: must be 'free' in a thermal transient (start = "
                          f"'cold', model.physics = {case.physics.physics!r}: the journal floats "
                          f"in quasi-static equilibrium), got {tr.journal!r}")
    if tr.supply_pressure_schedule is not None:
        raise ConfigError("transient.supply_pressure_schedule: not in a thermal transient "
                          "(start = 'cold' with thermal physics); the supply pressure is held")
    return simulate_thermal(case, t_end, progress)


def write_csv(result: Transient, path) -> Path:
    cols = result.table()
    with atomic_output(path, "csv") as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        w.writerows(np.column_stack(list(cols.values())).tolist())
    return Path(path)


def plot_transient(result: Transient, outdir) -> list[Path]:
    """Journal position, pad tilts, sump pressures and supply flow vs time (PNG files); for
    a thermal transient temperatures, clearance and growth, eccentricity, power and flow."""
    out = check_output_dir(outdir, "plot")
    t = result.t_s
    if not isinstance(result, Transient):
        return _plot_panels(t, _thermal_panels(result), out, "thermal transient", result.status,
                            logx=True)
    logx = t[-1] > 100 * max(t[1] if t.size > 1 else 1.0, 1e-12)
    n_pads = (result.coords.shape[1] - 4) // 2
    panels = [
        ("journal.png", "journal centre [um]",
         [("x", result.coords[:, 0] * 1e6), ("y", result.coords[:, 1] * 1e6)]),
        ("pad_tilts.png", "pad tilt [mrad]",
         [(f"pad {i + 1}", result.coords[:, 4 + 2 * i] * 1e3) for i in range(n_pads)]),
        ("sump_pressures.png", "sump pressure [kPa]",
         [(f"sump {j + 1}", result.sump_pressure_Pa[:, j] / 1e3)
          for j in range(result.sump_pressure_Pa.shape[1])]),
        ("flows.png", "flow [l/min]",
         [("supply (orifices)", result.supply_flow_m3_s * 6e4),
          ("sump leakage", result.leakage_flow_m3_s * 6e4),
          ("pad side leakage", result.side_flow_m3_s * 6e4)]),
    ]
    return _plot_panels(t, panels, out, None, result.status, logx)


def _thermal_panels(result):
    return [
        ("temperatures.png", "temperature [C]",
         [("max pad", result.max_pad_temperature_C), ("max film", result.max_film_temperature_C),
          ("journal", result.journal_temperature_C)]),
        ("clearance.png", "length [um]",
         [("effective clearance", result.effective_clearance_m * 1e6),
          ("journal growth", result.journal_growth_m * 1e6),
          ("minimum film", result.min_film_m * 1e6)]),
        ("eccentricity.png", "eccentricity ratio [-]", [("e / Cb", result.eccentricity_ratio)]),
        ("power_flow.png", "power loss [kW] / supply flow [l/min]",
         [("power loss [kW]", result.power_loss_W / 1e3),
          ("supply flow [l/min]", result.supply_flow_m3_s * 6e4)]),
    ]


def _plot_panels(t, panels, out, title, status, logx) -> list[Path]:
    """One PNG per panel (file name, y label, [(label, series)]) against time; on a log time
    axis t = 0 is left out. ``title`` None: each panel's label."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for name, label, series in panels:
        if not series:
            continue
        fig, ax = plt.subplots(figsize=(7, 4))
        for lab, y in series:
            ax.plot(t[1:] if logx else t, y[1:] if logx else y, label=lab)
        if logx:
            ax.set_xscale("log")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend()
        ax.set_title(f"{title or label} ({status})")
        fig.tight_layout()
        paths.append(save_figure(fig, out / name, "plot", dpi=120))
    return paths
