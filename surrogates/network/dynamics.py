"""Dynamic simulation of a lube-oil network: a DAE integrated by IDAS (SUNDIALS, via CasADi).

Differential states:

* the gas volume V of each accumulator [m3, scaled to litres]: ``dV/dt = -Q_acc``, with the
  node pressure tied to the gas by the polytropic law ``(p + p_atm) V^n = (p_pre + p_atm)
  V_pre^n`` (an algebraic equation);
* the speed n of each pump [rpm, scaled to krpm]: ``dn/dt = (n_target - n) / tau``, tau the
  pump's ``rundown_time_s`` after a trip and its ``start_time_s`` after a start.

The oil an accumulator discharges leaves at the temperature of its node at the start (the
stored oil's heat capacity is large against a transient of seconds).

Everything else (pressures, flows, temperatures) is algebraic: the steady equations of
``network.Assembly`` at each instant (no oil compressibility in the pipes, no thermal
inertia). The run starts from the steady state of ``[simulate] case``; events change
parameters at given times and the integration restarts there (IDAS computes the consistent
algebraic state):

    [[simulate.event]]
    t_s = 1.0
    action = "trip"          # "trip" | "start" (pump = ...) | "set" (parameter = ..., value = ...)
    pump = "pump_A"

Reported per bearing: the smallest flow and when it occurs, the first time the flow falls
below the bearing's ``min_flow_l_min`` and the total time below it.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from tpjb.budget import check, remaining, time_budget
from tpjb.errors import BudgetExceeded, ConfigError, ConvergenceError
from tpjb.interrupts import interruptible
from tpjb.io import atomic_output, check_output_dir, save_figure
from tpjb.schema import List, Num, Obj, Str

from .components import Q_SCALE

V_SCALE = 1e-3   # m3 per litre
N_SCALE = 1e3    # rpm per krpm


@dataclass
class Event:
    t_s: float
    action: str
    target: str          # pump or parameter name
    value: float = 0.0

    def label(self) -> str:
        """The event in words, e.g. ``trip pump_A at 2 s``, ``set tank.temperature_C = 70 at
        5 s``."""
        what = f"set {self.target} = {self.value:g}" if self.action == "set" else \
            f"{self.action} {self.target}"
        return f"{what} at {self.t_s:g} s"


@dataclass
class SimulationResult:
    """``t`` [s] and ``columns`` {output name: array over t}, SI units (as ``SteadyResult``),
    plus the states ``PUMP.speed_rpm`` and ``ACC.gas_volume_m3``; ``bearings`` the per-bearing
    flow report."""

    t: np.ndarray
    columns: dict
    bearings: dict
    events: list = field(default_factory=list)

    def to_csv(self, path) -> Path:
        with atomic_output(path, "csv") as tmp, open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t_s"] + list(self.columns))
            for i, t in enumerate(self.t):
                w.writerow([f"{t:.9g}"] + [f"{v[i]:.9g}" for v in self.columns.values()])
        return Path(path)

    def plot(self, out_dir, net) -> list:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        out = check_output_dir(out_dir, "plot")
        fig, ax = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
        for b in net.bearings:
            line, = ax[0].plot(self.t, self.columns[f"{b.name}.flow_m3_s"] / Q_SCALE, label=b.name)
            if b.element.min_flow_l_min > 0:
                ax[0].axhline(b.element.min_flow_l_min, ls="--", color=line.get_color(), lw=0.8)
        ax[0].set_ylabel("bearing flow [l/min]")
        for n in net.nodes:
            if n.pressure_Pa is None:
                ax[1].plot(self.t, self.columns[f"{n.name}.pressure_Pa"] / 1e5, label=n.name)
        ax[1].set_ylabel("pressure [bar g]")
        for p in net.pumps:
            ax[2].plot(self.t, self.columns[f"{p.name}.speed_rpm"], label=p.name)
        ax[2].set_ylabel("pump speed [rpm]")
        ax[2].set_xlabel("t [s]")
        for a in ax:
            # beside the axes: inside, the legend of many nodes covers the curves
            a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
            a.grid(alpha=0.3)
            for e in self.events:
                a.axvline(e.t_s, color="k", lw=0.5, alpha=0.5)
        for e in self.events:  # what each line is, once, at the top panel's top
            ax[0].annotate(e.label(), (e.t_s, 1.0), xycoords=("data", "axes fraction"),
                           xytext=(2, -2), textcoords="offset points", ha="left", va="top",
                           rotation=90, fontsize=7,
                           bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1})
        fig.tight_layout()
        return [save_figure(fig, out / "network_transient.png", "plot", dpi=120)]


EVENT = Obj({"t_s": Num(ge=0.0, lt=1e7), "action": Str(("trip", "start", "set")),
             "parameter": Str(), "value": Num(), "pump": Str()},
            optional=("parameter", "value", "pump"))
RTOL_MIN = 1e-14  # below about 100 machine epsilons IDAS cannot meet it (its initial-condition
# search at 1e-300 never returns)
SIMULATE = Obj({"case": Str(), "t_end_s": Num(gt=0.0, lt=1e7), "dt_s": Num(gt=0.0, lt=1e7),
                "rtol": Num(ge=RTOL_MIN, lt=1e-2), "event": List(EVENT)},
               optional=("case",), defaults={"t_end_s": 10.0, "dt_s": 0.01, "rtol": 1e-8,
                                             "event": []})


def read_events(net, raw: list) -> list:
    """The checked ``[[simulate.event]]`` tables: a pump's trip or start, or a parameter set
    to a value in its field's range (``Network.check_parameter``)."""
    events = []
    pumps = {p.name: p for p in net.pumps}
    for i, e in enumerate(raw):
        where = f"simulate.event[{i}]"
        need = ("parameter", "value") if e["action"] == "set" else ("pump",)
        for k in need:
            if k not in e:
                raise ConfigError(f"{where}.{k}: required with action = {e['action']!r}")
        for k in {"parameter", "value", "pump"} - set(need):
            if k in e:
                raise ConfigError(f"{where}.{k}: not with action = {e['action']!r}")
        if e["action"] == "set":
            name = e["parameter"]
            if name not in net.parameters:
                raise ConfigError(f"{where}.parameter: unknown parameter {name!r} "
                                  f"(parameters: {', '.join(net.parameters)})")
            events.append(Event(e["t_s"], "set", name,
                                net.check_parameter(name, e["value"], f"{where}.value")))
        else:
            if e["pump"] not in pumps:
                raise ConfigError(f"{where}.pump: unknown pump {e['pump']!r} (pumps: {', '.join(pumps)})")
            events.append(Event(e["t_s"], e["action"], e["pump"]))
    return sorted(events, key=lambda e: e.t_s)


CHUNK = 100  # output times per IDAS call
STEP_CAP = 100000  # IDAS steps between two output times, at most
FIRST_STEP_CAP = 1000  # of the first call, a single output time, which measures the step rate
MAX_OUTPUT_TIMES = 200_000  # of a simulation's output grid (t_end_s / dt_s): the rows it holds
# (about 0.6 kB each on the test plant) before anything is allocated


class _Steps:
    """Output times per IDAS call and the step cap of each, sized to the wall-time budget
    that is left. An IDAS call cannot be interrupted, so the budget is enforced by what each
    call may do: after a first call of one output time, the step rate measured so far gives
    the steps that the time left pays for, spread over the call's output times."""

    def __init__(self):
        self.steps, self.wall, self.n = 0, 0.0, CHUNK

    def plan(self, n_out: int, single: bool = False) -> tuple[int, int, bool]:
        """(output times, step cap per output time, whether the budget set the cap)."""
        left = remaining()
        if self.steps == 0:
            return 1, FIRST_STEP_CAP, False
        n = 1 if single else min(n_out, self.n)
        if left is None:
            return n, STEP_CAP, False
        afford = int(max(left, 0.0) * self.steps / max(self.wall, 1e-9) / n)
        return n, max(10, min(STEP_CAP, afford)), afford < STEP_CAP

    def measured(self, F, wall: float) -> None:
        self.steps += int(F.stats().get("nsteps", 0) or 0) + 1
        self.wall += wall


@contextlib.contextmanager
def _quiet(into):
    """CasADi's and SUNDIALS' prints (on the Python streams) into ``into`` instead of the
    terminal, unless TPJB_DEBUG is set."""
    if os.environ.get("TPJB_DEBUG"):
        yield
        return
    with contextlib.redirect_stderr(into), contextlib.redirect_stdout(into):
        yield


def _advance(net, dae, tol, c0, tout, x0, z0, pvec, steps: _Steps, xdot=None):
    """Integrate from ``c0`` through the output times ``tout`` (as many as the budget allows
    per call): (the times reached, X, Z) of one IDAS call. ``xdot``: the state derivatives
    where (x0, z0) continue an earlier call, consistent already (IDACalcIC runs only after an
    event: at a restart of a smooth run it can fail where no search is needed)."""
    single = False
    ic = {"calc_ic": True} if xdot is None else {"calc_ic": False, "init_xdot": xdot}
    while True:
        check(f"network {net.name!r} simulation at t = {c0:g} s")
        n, cap, by_budget = steps.plan(tout.size, single)
        chunk = tout[:n]
        # IDACalcIC scales its search by the first requested time: that of a full call,
        # however few output times this one takes (a close one makes it fail after events)
        F = ca.integrator("segment", "idas", dae, c0, chunk,
                          {"abstol": tol, "reltol": tol, "max_num_steps": cap,
                           "first_time": float(tout[min(CHUNK, tout.size) - 1]),
                           "disable_internal_warnings": not os.environ.get("TPJB_DEBUG"), **ic})
        t0 = time.perf_counter()
        said = io.StringIO()  # SUNDIALS' messages: folded into the one line of a failure
        try:
            with interruptible(), _quiet(said):
                sol = F(x0=x0, z0=z0, p=pvec)
        except RuntimeError as err:
            steps.measured(F, time.perf_counter() - t0)
            msg = str(err).splitlines()[-1][:200]
            last = [ln.strip() for ln in said.getvalue().splitlines() if ln.strip()]
            msg += f"; IDAS: {last[-1][:160]}" if last and "TOO_MUCH_WORK" not in msg else ""
            if "TOO_MUCH_WORK" in msg and (by_budget or cap < STEP_CAP):
                if by_budget and single:
                    raise BudgetExceeded(
                        f"network {net.name!r} simulation at t = {c0:g} s: stopped at the "
                        f"wall-time budget of {net.max_time_s:g} s ([network] max_time_s): the "
                        f"next output time needs more IDAS steps than the time left allows"
                    ) from None
                # the first call's cap, or a cap spread over too many output times: fewer
                single, steps.n = True, max(1, steps.n // 4)
                continue
            raise ConvergenceError(f"network {net.name!r}: IDAS failed between t = {c0:g} "
                                   f"and {chunk[-1]:g} s ({msg})") from None
        steps.measured(F, time.perf_counter() - t0)
        steps.n = min(CHUNK, 2 * steps.n)
        return chunk, np.asarray(sol["xf"]), np.asarray(sol["zf"])


def simulate(net, case=None, t_end_s=None, dt_s=None, events=None, rtol=None) -> SimulationResult:
    """Integrate the network from the steady state of ``case`` through ``events``; arguments
    left None come from the TOML's ``[simulate]`` table. Past ``[network] max_time_s`` of wall
    time it ends with ``BudgetExceeded``."""
    with time_budget(net.max_time_s, "[network] max_time_s"):
        return _simulate(net, case, t_end_s, dt_s, events, rtol)


def _simulate(net, case, t_end_s, dt_s, events, rtol) -> SimulationResult:
    t = SIMULATE.read(net.raw.get("simulate"), "simulate")
    case = case if case is not None else t.get("case", net.case().name)
    t_end = t["t_end_s"] if t_end_s is None else SIMULATE.check("t_end_s", t_end_s, "t_end_s")
    dt = t["dt_s"] if dt_s is None else SIMULATE.check("dt_s", dt_s, "dt_s")
    tol = t["rtol"] if rtol is None else SIMULATE.check("rtol", rtol, "rtol")
    if events is None:
        evs = read_events(net, t["event"])
    else:  # given in Python: a set event in its parameter's range as well
        evs = sorted(events, key=lambda e: e.t_s)
        for i, e in enumerate(evs):
            if e.action == "set":
                net.check_parameter(e.target, e.value, f"events[{i}].value")
    if not 0 < dt <= t_end:
        raise ConfigError(f"simulate.dt_s: must be in (0, t_end_s = {t_end:g}], got {dt:g}")
    if t_end / dt > MAX_OUTPUT_TIMES:
        raise ConfigError(f"simulate.t_end_s, simulate.dt_s: {t_end:g} s in steps of {dt:g} s "
                          f"are {t_end / dt:.3g} output times, more than {MAX_OUTPUT_TIMES:.0e}; "
                          "use a larger dt_s or a shorter t_end_s")
    asm = net.assembly
    steady = net.solve(case)
    pumps, accs = net.pumps, net.accumulators
    # DAE symbols: states (gas volumes [l], pump speeds [krpm]), algebraic z, parameters
    x = ca.SX.sym("x", len(accs) + len(pumps))
    z = ca.SX.sym("z", asm.nz)
    p = ca.SX.sym("p", len(asm.pnames))
    tau = ca.SX.sym("tau", len(pumps))
    vols = {a.name: x[i] * V_SCALE for i, a in enumerate(accs)}
    speeds = {pu.name: x[len(accs) + i] * N_SCALE for i, pu in enumerate(pumps)}
    stored = {a.name: steady[f"{a.node}.temperature_C"] for a in accs}
    alg, _, out = asm.equations(z, p, speeds=speeds, gas_volumes=vols, stored_C=stored)
    ode = [-z[asm.ia[a.name]] * Q_SCALE / V_SCALE for a in accs]
    ode += [(p[asm.pnames.index(f"{pu.name}.speed_rpm")] / N_SCALE - x[len(accs) + i]) / tau[i]
            for i, pu in enumerate(pumps)]
    for pu in pumps:
        out[f"{pu.name}.speed_rpm"] = speeds[pu.name]
    names = list(out)
    pp = ca.vertcat(p, tau)
    dae = {"x": x, "z": z, "p": pp, "ode": ca.vertcat(*ode), "alg": ca.vertcat(*alg)}
    y_fun = ca.Function("y", [x, z, pp], [ca.vertcat(*out.values())])
    xdot_fun = ca.Function("xdot", [x, z, pp], [dae["ode"]])
    # initial state: the steady solution
    par = steady.p.copy()
    taus = np.array([pu.element.rundown_time_s for pu in pumps])
    x0 = np.array([steady[f"{a.name}.gas_volume_m3"] / V_SCALE for a in accs]
                  + [par[asm.pnames.index(f"{pu.name}.speed_rpm")] / N_SCALE for pu in pumps])
    z0 = steady.z.copy()
    cuts = sorted({e.t_s for e in evs if 0 <= e.t_s < t_end} | {0.0, t_end})
    grid = np.unique(np.concatenate([np.arange(0.0, t_end + 0.5 * dt, dt)[:-1], [t_end], cuts]))
    steps = _Steps()
    times, rows = [0.0], [np.asarray(y_fun(x0, z0, np.concatenate([par, taus]))).ravel()]
    for t0, t1 in zip(cuts[:-1], cuts[1:]):
        for e in evs:
            if e.t_s == t0:
                _apply(e, net, asm, par, taus, pumps)
        tout = grid[(grid > t0) & (grid <= t1)]
        # in calls of as many output times as the wall-time budget left allows (_Steps)
        c0, pvec, xdot = t0, np.concatenate([par, taus]), None
        while tout.size:
            chunk, X, Z = _advance(net, dae, tol, c0, tout, x0, z0, pvec, steps, xdot)
            xdot = np.asarray(xdot_fun(X[:, -1], Z[:, -1], pvec)).ravel().tolist()
            for k, tk in enumerate(chunk):
                times.append(tk)
                rows.append(np.asarray(y_fun(X[:, k], Z[:, k], pvec)).ravel())
            x0, z0, c0, tout = X[:, -1], Z[:, -1], chunk[-1], tout[chunk.size:]
    tt = np.array(times)
    Y = np.array(rows)
    cols = {k: Y[:, i] for i, k in enumerate(names)}
    t_first = evs[0].t_s if evs else 0.0
    return SimulationResult(tt, cols, {b.name: _bearing_report(tt, cols[f"{b.name}.flow_m3_s"] / Q_SCALE,
                                                               b.element.min_flow_l_min, t_first)
                                       for b in net.bearings}, evs)


def _apply(e: Event, net, asm, par, taus, pumps):
    if e.action == "set":
        par[asm.pnames.index(e.target)] = e.value
        return
    i = [pu.name for pu in pumps].index(e.target)
    el = pumps[i].element
    par[asm.pnames.index(f"{e.target}.speed_rpm")] = 0.0 if e.action == "trip" else el.rated_speed_rpm
    taus[i] = el.rundown_time_s if e.action == "trip" else el.start_time_s


def _bearing_report(t, q_l_min, q_min, t_first_event) -> dict:
    """Smallest flow, first time below the minimum flow and the time spent below it (linear
    interpolation between output steps)."""
    below = q_l_min < q_min
    first = None
    if below.any():
        k = int(np.argmax(below))
        first = float(t[k]) if k == 0 else float(
            t[k - 1] + (t[k] - t[k - 1]) * (q_l_min[k - 1] - q_min) / (q_l_min[k - 1] - q_l_min[k]))
    s = q_l_min - q_min
    time_below = 0.0
    for k in range(1, len(t)):
        a, b, h = s[k - 1], s[k], t[k] - t[k - 1]
        if a < 0 and b < 0:
            time_below += h
        elif (a < 0) != (b < 0):
            time_below += h * (-min(a, b)) / abs(b - a)
    i = int(np.argmin(q_l_min))
    return {"min_flow_limit_l_min": q_min, "min_flow_l_min": float(q_l_min[i]), "t_min_flow_s": float(t[i]),
            "first_below_min_s": first,
            "time_above_min_after_first_event_s": (None if first is None else first - t_first_event),
            "time_below_min_s": time_below}
