"""Figures of the rotor analyses: Campbell diagram, unbalance response (Bode amplitude and
phase) and the nonlinear run-up. Speeds in rpm, frequencies in cpm, amplitudes in um on the
axes; each function writes one PNG through ``tpjb.io.save_figure`` and returns its path."""

from __future__ import annotations

import math

import numpy as np

from tpjb.io import save_figure

RPM = 30 / math.pi


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, ax, path, xlabel, ylabel, title=""):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path, "--plot", dpi=110)


def _mark_criticals(ax, critical_rad_s, label=True):
    """Vertical lines at the critical speeds, each labelled with its rpm at the axes' top."""
    for w in critical_rad_s or ():
        ax.axvline(w * RPM, color="r", lw=0.8, ls=":")
        if label:
            ax.annotate(f"{w * RPM:.0f} rpm", (w * RPM, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(2, -2), textcoords="offset points", ha="left", va="top",
                        rotation=90, fontsize=8, color="r")


def plot_campbell(cb, path, title="blue forward, orange backward", critical_rad_s=None):
    """Damped frequencies vs speed of the modes with log dec < 2, the 1x line and the
    critical speeds (``critical_rad_s``, default ``cb.critical_speeds()``); the written path."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    for m in range(cb.frequency_rad_s.shape[1]):
        ok = cb.log_decrement[:, m] < 2.0
        ax.plot(cb.speeds_rad_s[ok] * RPM, cb.frequency_rad_s[ok, m] * RPM, ".",
                color="C0" if cb.forward[:, m].mean() > 0.5 else "C1")
    ax.plot(cb.speeds_rad_s[[0, -1]] * RPM, cb.speeds_rad_s[[0, -1]] * RPM, "k--", label="1x")
    crit = cb.critical_speeds() if critical_rad_s is None else critical_rad_s
    _mark_criticals(ax, crit)
    ax.plot([], [], "r:", label="critical speeds")
    return _save(fig, ax, path, "speed [rpm]", "damped frequency [cpm] (log dec < 2)", title)


def plot_bode(speeds_rad_s, nodes, path, critical_rad_s=()):
    """Bode plot of the unbalance response at each response node (``nodes``: dicts with
    ``z_m``, ``major_semi_axis_m`` and optionally ``phase_lag_x_deg``, as the rotor JSON
    holds them): the major semi-axis above, the x probe's phase lag behind the heavy spot
    below, the critical speeds ``critical_rad_s`` marked on both."""
    plt = _pyplot()
    phase = any("phase_lag_x_deg" in nd for nd in nodes)
    fig, axes = plt.subplots(2 if phase else 1, 1, figsize=(7, 7 if phase else 5), sharex=True,
                             squeeze=False, gridspec_kw={"height_ratios": [2, 1] if phase else [1]})
    ax = axes[0, 0]
    rpm = np.asarray(speeds_rad_s) * RPM
    for nd in nodes:
        ax.semilogy(rpm, np.array(nd["major_semi_axis_m"]) * 1e6, label=f"z = {nd['z_m']:.3f} m")
    _mark_criticals(ax, critical_rad_s)
    if not phase:
        return _save(fig, ax, path, "speed [rpm]", "major semi-axis [um]")
    ax.set_ylabel("major semi-axis [um]")
    ax.legend()
    ax.grid(True, alpha=0.3)
    ph = axes[1, 0]
    for nd in nodes:
        if "phase_lag_x_deg" in nd:
            # unwrapped so the lag grows through each critical instead of jumping at 360
            lag = np.degrees(np.unwrap(np.radians(nd["phase_lag_x_deg"])))
            ph.plot(rpm, lag, label=f"z = {nd['z_m']:.3f} m")
    _mark_criticals(ph, critical_rad_s, label=False)
    from matplotlib.ticker import MultipleLocator

    ph.yaxis.set_major_locator(MultipleLocator(90))
    return _save(fig, ph, path, "speed [rpm]", "phase lag, x probe [deg]")


def fft_extent_cpm(f_cpm, spec, top_rpm, harmonics=3.0, fraction=0.01) -> float:
    """The right end of an FFT axis: up to ``harmonics`` times the top running speed, or
    further to the highest frequency whose amplitude is above ``fraction`` of the peak, with a
    tenth to spare, never past the Nyquist frequency. The resampled spectrum runs to a
    Nyquist frequency far above the rotor's content, which an axis over all of it squeezes
    against the left edge."""
    content = f_cpm[spec >= fraction * spec.max()].max() if spec.max() > 0 else 0.0
    return float(min(f_cpm[-1], 1.1 * max(harmonics * top_rpm, content)))


def plot_runup(tr, s, path):
    """Run-up of ``tr`` (a ``RotorTransient``) at the first response node: amplitude against
    speed, the orbit about the static position, the FFT of the last quarter; the written path."""
    plt = _pyplot()
    n = s.response_nodes[0]
    x = (tr.q[:, 4 * n] - tr.q[0, 4 * n]) * 1e6
    y = (tr.q[:, 4 * n + 1] - tr.q[0, 4 * n + 1]) * 1e6
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    axes[0].plot(tr.speed_rad_s * RPM, np.hypot(x, y))
    axes[0].set_xlabel("speed [rpm]")
    axes[0].set_ylabel(f"|displacement| at z = {s.rotor.node_z[n]:.3f} m [um]")
    axes[1].plot(x, y, lw=0.5)
    # equal scales by widening the data limits, not by shrinking the box to a sliver (whose
    # x tick labels then overrun each other)
    axes[1].set_aspect("equal", adjustable="datalim")
    axes[1].set_xlabel("x [um]")
    axes[1].set_ylabel("y [um]")
    axes[1].set_title("orbit (about the static position)")
    # FFT of the last quarter, resampled uniformly
    t = np.linspace(tr.t_s[int(0.75 * tr.t_s.size)], tr.t_s[-1], 4096)
    xs = np.interp(t, tr.t_s, x)
    spec = np.abs(np.fft.rfft((xs - xs.mean()) * np.hanning(t.size))) * 2 / t.size
    f = np.fft.rfftfreq(t.size, t[1] - t[0])
    axes[2].semilogy(f * 60, spec + 1e-12)
    axes[2].set_xlim(0.0, fft_extent_cpm(f * 60, spec, tr.speed_rad_s.max() * RPM))
    axes[2].set_xlabel("frequency [cpm]")
    axes[2].set_ylabel("x amplitude [um]")
    axes[2].set_title("FFT, last quarter of the run-up")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path, "--plot", dpi=110)
