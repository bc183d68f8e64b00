"""Lube-oil network: TOML description, assembly into CasADi equations, steady solve.

A network is a graph of nodes joined by branches (``components``): pumps, valves, orifices,
pipes, filter, cooler, a 3-way temperature control valve and the bearings; pressurised gas
accumulators sit on nodes. A node with a fixed pressure is a reservoir (with a fixed
``temperature_C``) or a drain (its temperature mixed from what flows in).

Unknowns (scaled to order one): free node pressures [bar], branch flows [l/min], internal
pressures (bearing behind a restrictor) [bar], accumulator flows [l/min] and the temperatures
of the nodes without a fixed one [degC / 100]. Equations: each branch's law, mass balance at
every free node (mass flow rho(T_from) Q), the accumulator (no flow at steady state; gas law in
the dynamic model) and the energy balance at every node of unknown temperature, by mixing what
flows in (equal specific heats; smooth upwinding ``max(m, 0)``):
``sum_in m (T_in - T_node) = 0``, with ``T_in`` the branch's outlet temperature.

Every value a case or the optimiser may change is a *parameter* named ``component.key``
(``pump_A.speed_rpm``, ``pcv.setpoint_Pa``, ``B1.restrictor_diameter_m``, ``tank.temperature_C``):
``Network.parameter_names``. The steady state is ``casadi.rootfinder`` (Newton) on the
equations as a function of the parameters, so its derivatives follow from the implicit
function theorem; from cold, damped Newton and a continuation from the file's own values
back it up (``Assembly.solve``).

Units: SI (Pa gauge, m3/s, kg/s, W, m), temperatures in degC.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from tpjb.budget import check, time_budget
from tpjb.errors import ConfigError, ConvergenceError
from tpjb.interrupts import interruptible
from tpjb.schema import (
    Either, Int, Map, Num, Obj, Str, field_spec, in_file, param, read_toml, table_of,
    unknown_key,
)

from .components import (BEARINGS, ELEMENTS, G, OIL_C, P_SCALE, Q_SCALE, T_SCALE, Bearing,
                         CheckValve, Cooler, Port, Pump, ReliefValve, SurrogateBearing,
                         TemperatureControlValve, smax0)
from .oil import VALID_C, Oil

# Smoothing of the upwind weights max(m, 0) of the energy balance [m3/s] (0.1 l/min): it keeps
# stagnant nodes (a closed branch, a stopped pump) well determined, as the mean of their
# neighbours, and moves working-point temperatures by (EPS_MIX / Q)^2 / 4 of the
# neighbours' differences (< 1e-6 K at 100 l/min).
EPS_MIX = 0.1 * Q_SCALE
# a node through which less than this flows has no supply (0.1 l/min: a thousandth of what a
# journal bearing of the smallest industrial size takes)
NO_FLOW_M3_S = 0.1 / 6e4


@dataclass
class Node:
    name: str = param(spec=Str(), doc="unique, without '.'")
    elevation_m: float = param(0.0, Num(gt=-1e4, lt=1e4), "[m]")
    pressure_Pa: float | None = param(None, Num(lt=1e9), "fixed (reservoir or drain), gauge, "
                                      "above -atmospheric_pressure_Pa [Pa]")
    temperature_C: float | None = param(None, OIL_C, "fixed (reservoir); only with a fixed "
                                        "pressure [degC]")


@dataclass
class Branch:
    name: str
    element: object
    from_node: str
    to_node: str


@dataclass
class Accumulator:
    """Gas-charged accumulator on a node: p_abs V^n = (p_pre + p_atm) V_pre^n."""

    name: str = param(spec=Str(), doc="unique, without '.'")
    node: str = param(spec=Str(), doc="a node without a fixed pressure")
    precharge_pressure_Pa: float = param(spec=Num(ge=0.0, lt=1e9), doc="gauge, at gas_volume_m3")
    gas_volume_m3: float = param(spec=Num(gt=0.0, lt=1e3), doc="[m3]")
    polytropic_n: float = param(1.4, Num(ge=1.0, lt=2.0), "gas exponent")


@dataclass
class Case:
    name: str
    values: dict   # parameter name -> value


@dataclass
class Network:
    """The parsed network (build with ``load_network`` or ``make_network``)."""

    name: str
    oil: Oil
    nodes: list
    branches: list
    accumulators: list
    cases: list
    atmospheric_pressure_Pa: float = 101325.0
    tol: float = 1e-10
    max_iter: int = 100
    root: Path = Path(".")
    raw: dict = field(default_factory=dict)   # the TOML data (simulate / optimise read theirs)
    max_time_s: float = 120.0   # wall-time budget of a solve, a simulation, an optimisation

    def __post_init__(self):
        self._asm = None

    # -- parameters --------------------------------------------------------------------------
    @property
    def parameters(self) -> dict:
        """Every parameter name and its default value (the TOML's)."""
        out = {}
        for n in self.nodes:
            if n.pressure_Pa is not None:
                out[f"{n.name}.pressure_Pa"] = n.pressure_Pa
            if n.temperature_C is not None:
                out[f"{n.name}.temperature_C"] = n.temperature_C
        for b in self.branches:
            for k, v in b.element.parameters().items():
                out[f"{b.name}.{k}"] = v
        return out

    @property
    def parameter_names(self) -> list:
        return list(self.parameters)

    def check_parameter(self, key: str, value, where: str) -> float:
        """``value`` for the parameter ``key`` (``component.field``), checked with the
        field's own range (the one its table in the file has): a case's ``set``, a ``set``
        event and an optimiser's bounds admit what the file would."""
        if key not in self.parameters:
            unknown_key(where[:-len(key) - 1] if where.endswith("." + key) else where, key,
                        self.parameters, "parameter")
        name, field_name = key.split(".", 1)
        node = next((n for n in self.nodes if n.name == name), None)
        if node is not None:
            return _pressure(field_spec(Node, field_name)(value, where), where,
                             self.atmospheric_pressure_Pa)
        el = next(b.element for b in self.branches if b.name == name)
        spec = field_spec(type(el), field_name) or field_spec(Cooler, field_name)
        return spec(value, where)

    @property
    def bearings(self) -> list:
        return [b for b in self.branches if isinstance(b.element, Bearing)]

    @property
    def pumps(self) -> list:
        return [b for b in self.branches if isinstance(b.element, Pump)]

    def case(self, name=None) -> Case:
        if not self.cases and name in (None, "default"):
            return Case("default", {})   # the TOML's values as they are
        if name is None:
            return self.cases[0]
        for c in self.cases:
            if c.name == name:
                return c
        raise ConfigError(f"case: unknown case {name!r} (cases: {', '.join(c.name for c in self.cases)})")

    def parameter_vector(self, case=None, **overrides) -> np.ndarray:
        """Parameter values of a case (a Case, a case name or None for the first) with
        ``overrides`` {name: value} on top."""
        c = case if isinstance(case, Case) else self.case(case)
        vals = {**self.parameters, **c.values, **overrides}
        unknown = [k for k in vals if k not in self.parameters]
        if unknown:
            raise ConfigError(f"parameter {unknown[0]!r}: unknown (parameters: {', '.join(self.parameters)})")
        return np.array([float(vals[k]) for k in self.parameters])

    # -- assembly and solve ------------------------------------------------------------------
    @property
    def assembly(self) -> Assembly:
        if self._asm is None:
            self._asm = Assembly(self)
        return self._asm

    def solve(self, case=None, guess=None, **overrides) -> SteadyResult:
        """Steady state of a case (see ``parameter_vector``); ``guess`` a previous result or z."""
        p = self.parameter_vector(case, **overrides)
        name = case.name if isinstance(case, Case) else self.case(case).name
        return self.assembly.solve(p, guess, name)


class Assembly:
    """The network's unknowns, equations and outputs as CasADi SX functions."""

    @interruptible()  # CasADi graphs built: Ctrl-C and SIGTERM held until they are
    def __init__(self, net: Network):
        self.net = net
        self.node = {n.name: n for n in net.nodes}
        self.free = [n.name for n in net.nodes if n.pressure_Pa is None]
        self.hot = [n.name for n in net.nodes if n.temperature_C is None]   # unknown temperature
        self.pnames = net.parameter_names
        self.rho_ref = float(net.oil.density(40.0))
        labels, k = [], 0
        self.ip = {}
        for n in self.free:
            self.ip[n] = k
            k += 1
            labels.append(f"pressure of node {n!r}")
        self.iq = {}
        for b in net.branches:
            self.iq[b.name] = list(range(k, k + b.element.n_flows))
            k += b.element.n_flows
            labels += [f"flow of branch {b.name!r}"] * b.element.n_flows
        self.ix = {}
        for b in net.branches:
            self.ix[b.name] = list(range(k, k + b.element.n_internal))
            k += b.element.n_internal
            labels += [f"internal pressure of {b.name!r}"] * b.element.n_internal
        self.ia = {}
        for a in net.accumulators:
            self.ia[a.name] = k
            k += 1
            labels.append(f"flow into accumulator {a.name!r}")
        self.iT = {}
        for n in self.hot:
            self.iT[n] = k
            k += 1
            labels.append(f"temperature of node {n!r}")
        self.nz, self.unknown_labels = k, labels
        z, p = ca.SX.sym("z", self.nz), ca.SX.sym("p", len(self.pnames))
        r, self.equation_labels, out = self.equations(z, p)
        self.output_names = list(out)
        r = ca.vertcat(*r)
        self.residual = ca.Function("residual", [z, p], [r], ["z", "p"], ["r"])
        self.residual_jacobian = ca.Function("rj", [z, p], [r, ca.jacobian(r, z)])
        self.outputs = ca.Function("outputs", [z, p], [ca.vertcat(*out.values())], ["z", "p"], ["y"])
        # hydraulics alone at frozen temperatures: the first stage of the default start
        hyd = [i for i in range(self.nz) if i not in set(self.iT.values())]
        ieq = [i for i, lab in enumerate(self.equation_labels) if not lab.startswith("energy")]
        zh, zT = ca.SX.sym("zh", len(hyd)), ca.SX.sym("zT", len(self.iT))
        zfull = ca.SX.zeros(self.nz)
        zfull[hyd] = zh
        zfull[list(self.iT.values())] = zT
        rh = self.residual(zfull, p)[ieq]
        self._hyd = hyd
        self.hydraulic = ca.rootfinder("hydraulic", "newton",
                                       ca.Function("rh", [zh, ca.vertcat(p, zT)], [rh]),
                                       {"abstol": net.tol, "max_iter": net.max_iter, "error_on_fail": False,
                                        "show_eval_warnings": False})
        self.solver = ca.rootfinder("steady", "newton", self.residual,
                                    {"abstol": net.tol, "max_iter": net.max_iter, "error_on_fail": False,
                                     "show_eval_warnings": False})

    # -- equations ---------------------------------------------------------------------------
    @interruptible()
    def equations(self, z, p, speeds=None, gas_volumes=None, stored_C=None):
        """Residuals, their labels and the named outputs at unknowns z and parameters p.
        ``speeds`` {pump: expr} replaces the pumps' speed parameters and ``gas_volumes``
        {accumulator: expr} makes the accumulators' gas law an equation (dynamic model), with
        ``stored_C`` {accumulator: temperature of the oil it holds}."""
        net, oil = self.net, self.net.oil
        par = dict(zip(self.pnames, ca.vertsplit(p)))
        if speeds:
            par.update({f"{k}.speed_rpm": v for k, v in speeds.items()})
        P, T = {}, {}
        for n in net.nodes:
            P[n.name] = z[self.ip[n.name]] * P_SCALE if n.name in self.ip else par[f"{n.name}.pressure_Pa"]
            T[n.name] = z[self.iT[n.name]] * T_SCALE if n.name in self.iT else par[f"{n.name}.temperature_C"]
        mass_in = {n: 0 for n in self.free}
        heat_in = {n: 0 for n in self.hot}
        res, labels, out = [], [], {}
        for n in net.nodes:
            out[f"{n.name}.pressure_Pa"] = P[n.name]
            out[f"{n.name}.temperature_C"] = T[n.name]
        pump_flow = pump_power = bearing_flow = 0
        for b in net.branches:
            el, a, c = b.element, b.from_node, b.to_node
            rho = oil.density(T[a])
            dz = self.node[a].elevation_m - self.node[c].elevation_m
            q = [z[i] * Q_SCALE for i in self.iq[b.name]]
            x = [z[i] * P_SCALE for i in self.ix[b.name]]
            local = {k: par[f"{b.name}.{k}"] for k in el.parameters()}
            s = Port(P[a] - P[c] + rho * G * dz, P[a], P[c], T[a], T[c], q, x, local, oil, rho,
                     oil.viscosity(T[a]), oil.specific_heat(T[a]))
            r = el.residuals(s)
            res += r
            labels += [f"law of branch {b.name!r}"] * len(r)
            for qk, T_out, fname in zip(q, el.outlet_temperatures(s), el.flow_names):
                m = rho * qk
                key = b.name + (f".{fname}" if fname else "")
                out[f"{key}.flow_m3_s"] = qk
                out[f"{key}.mass_flow_kg_s"] = m
                if a in mass_in:
                    mass_in[a] = mass_in[a] - m
                if c in mass_in:
                    mass_in[c] = mass_in[c] + m
                m_eps = rho * EPS_MIX
                if c in heat_in:
                    heat_in[c] = heat_in[c] + smax0(m, m_eps) * (T_out - T[c])
                if a in heat_in:   # reverse flow carries the to-node's oil back unchanged
                    heat_in[a] = heat_in[a] + smax0(-m, m_eps) * (T[c] - T[a])
            for k, v in el.outputs(s).items():
                out[f"{b.name}.{k}"] = v
            if isinstance(el, Pump):
                pump_flow = pump_flow + q[0]
                pump_power = pump_power + el.power_W(s)
            if isinstance(el, Bearing):
                bearing_flow = bearing_flow + q[0]
        for acc in net.accumulators:
            qa = z[self.ia[acc.name]] * Q_SCALE
            mass_in[acc.node] = mass_in[acc.node] - oil.density(T[acc.node]) * qa
            out[f"{acc.name}.flow_m3_s"] = qa
            pa = net.atmospheric_pressure_Pa
            pre = acc.precharge_pressure_Pa + pa
            if gas_volumes is None:
                res.append(qa / Q_SCALE)   # steady: no flow; the gas volume follows the pressure
                V = acc.gas_volume_m3 * (pre / (P[acc.node] + pa)) ** (1.0 / acc.polytropic_n)
            else:
                V = gas_volumes[acc.name]
                res.append((P[acc.node] + pa - pre * (acc.gas_volume_m3 / V) ** acc.polytropic_n) / P_SCALE)
            labels.append(f"accumulator {acc.name!r}")
            out[f"{acc.name}.gas_volume_m3"] = V
            if gas_volumes is not None and acc.node in heat_in:
                # discharged oil leaves at the temperature it was stored at (the start's)
                m_out = -oil.density(T[acc.node]) * qa
                heat_in[acc.node] = heat_in[acc.node] + smax0(m_out, self.rho_ref * EPS_MIX) * (
                    stored_C[acc.name] - T[acc.node])
        m_scale = self.rho_ref * Q_SCALE
        for n in self.free:
            res.append(mass_in[n] / m_scale)
            labels.append(f"mass balance at node {n!r}")
        for n in self.hot:
            res.append(heat_in[n] / (m_scale * T_SCALE))
            labels.append(f"energy balance at node {n!r}")
        out["total.pump_flow_m3_s"] = pump_flow
        out["total.pump_power_W"] = pump_power
        out["total.bearing_flow_m3_s"] = bearing_flow
        return res, labels, out

    # -- initial guess and solve -------------------------------------------------------------
    def guess(self, p) -> np.ndarray:
        """A start for Newton: the hydraulics solved at the mean reservoir temperature
        everywhere, from free pressures at half the highest source pressure (fixed pressures
        and the running pumps' shut-off pressures) and 1 l/min in every branch."""
        net = self.net
        vals = dict(zip(self.pnames, p))
        rho = self.rho_ref
        high = [v for k, v in vals.items() if k.endswith(".pressure_Pa")]
        for b in net.pumps:
            s = vals[f"{b.name}.speed_rpm"] / b.element.rated_speed_rpm
            if hasattr(b.element, "a0_m"):
                high.append(rho * G * b.element.a0_m * s * s)
        p0 = 0.5 * max(high + [1e5])
        temps = [v for k, v in vals.items() if k.endswith(".temperature_C")] or [40.0]
        z = np.zeros(self.nz)
        for i in self.ip.values():
            z[i] = p0 / P_SCALE
        for ii in self.iq.values():
            z[ii] = 1.0
        for ii in self.ix.values():
            z[ii] = 0.5 * p0 / P_SCALE
        for i in self.iT.values():
            z[i] = np.mean(temps) / T_SCALE
        zT = z[list(self.iT.values())]
        with interruptible():
            zh = np.asarray(self.hydraulic(z[self._hyd], np.concatenate([p, zT]))).ravel()
        if np.all(np.isfinite(zh)):
            z[self._hyd] = zh
        return z

    def _converged(self, r) -> bool:
        return bool(np.all(np.isfinite(r)) and np.abs(r).max() <= 10 * self.net.tol)

    def _newton(self, z0, p):
        with interruptible():
            z = np.asarray(self.solver(z0, p)).ravel()
        r = np.asarray(self.residual(z, p)).ravel()
        return z, r, self._converged(r), int(self.solver.stats().get("iter_count", 0))

    def _damped_newton(self, z, p):
        """Newton steps shortened (halved) until |r| falls by the Armijo fraction: from a
        start where the full steps overshoot (a TCV or PCV near its stops, a check valve near
        cracking), |r| falls at every step, so it converges wherever the Jacobian stays
        regular. Returns the last iterate."""
        r, J = (np.asarray(v) for v in self.residual_jacobian(z, p))
        r = r.ravel()
        for it in range(1, self.net.max_iter + 1):
            if self._converged(r):
                return z, r, True, it - 1
            check(f"network {self.net.name!r} steady solve (damped Newton, iteration {it})",
                  float(np.abs(r).max()) if np.all(np.isfinite(r)) else None)
            norm = np.linalg.norm(r)
            dz = np.linalg.lstsq(J, -r, rcond=None)[0]
            t = 1.0
            while t >= 1e-10:
                r_t, J_t = (np.asarray(v) for v in self.residual_jacobian(z + t * dz, p))
                r_t = r_t.ravel()
                if np.all(np.isfinite(r_t)) and np.linalg.norm(r_t) <= (1.0 - 1e-4 * t) * norm:
                    break
                t /= 2.0
            else:
                return z, r, False, it   # stalled: no step along Newton's reduces |r|
            z, r, J = z + t * dz, r_t, J_t
        return z, r, self._converged(r), self.net.max_iter

    def _solve_at(self, z0, p):
        """Full Newton steps (the rootfinder), then damped ones from the same start."""
        z, r, ok, iters = self._newton(z0, p)
        # the rootfinder cannot be stopped inside: the budget is held between its calls
        check(f"network {self.net.name!r} steady solve (full Newton, {iters} iterations)",
              float(np.abs(r).max()) if np.all(np.isfinite(r)) else None)
        if ok:
            return z, r, True, iters
        zd, rd, ok, it = self._damped_newton(np.asarray(z0, float), p)
        return zd, rd, ok, iters + it

    def _continuation(self, p_a, z, p, max_tries=40):
        """Solves along p(s) = p_a + s (p - p_a), s from 0 to 1, from the state z at p_a
        (steps doubled on success, quartered on failure). Returns z, r, ok, iterations and
        the fraction of the way reached."""
        s, step, iters, r = 0.0, 1.0, 0, np.asarray(self.residual(z, p_a)).ravel()
        for _ in range(max_tries):
            check(f"network {self.net.name!r} steady solve (continuation at {s:.0%} of the way)")
            step = min(step, 1.0 - s)
            z_try, r_try, ok, it = self._solve_at(z, p_a + (s + step) * (p - p_a))
            iters += it
            if ok:
                s, z, r, step = s + step, z_try, r_try, 2.0 * step
                if s >= 1.0:
                    return z, r, True, iters, s
            else:
                step /= 4.0
        return z, r, False, iters, s

    def solve(self, p, guess=None, case_name="") -> SteadyResult:
        """Newton from ``guess`` (a result or z; default ``guess(p)``), full steps then damped;
        if that fails, a continuation in the parameters from the file's own values (the
        nominal state, itself solved from ``guess``) to p. Nothing is carried over from an
        earlier solve, so a case solves alike alone, in a sweep or in a fresh process."""
        p = np.asarray(p, float)
        z0 = self.guess(p) if guess is None else np.asarray(getattr(guess, "z", guess), float)
        with time_budget(self.net.max_time_s, "[network] max_time_s"):
            z, r, ok, iters = self._solve_at(z0, p)
            reached = None
            p_nom = np.array([float(v) for v in self.net.parameters.values()])
            if not ok and not np.array_equal(p_nom, p):
                z_nom, r_nom, ok_nom, it = self._solve_at(self.guess(p_nom), p_nom)
                iters += it
                if ok_nom:
                    z, r, ok, it, reached = self._continuation(p_nom, z_nom, p)
                    iters += it
                    if not ok:   # the residual reported is the target's, not the last step's
                        r = np.asarray(self.residual(z, p)).ravel()
        if not ok:
            bad = ~np.isfinite(r)
            worst = int(np.argmax(bad)) if bad.any() else int(np.argmax(np.abs(r)))
            how = ("" if reached is None else
                   f"; the continuation from the file's own values reached {reached:.0%} of the way")
            raise ConvergenceError(
                f"network {self.net.name!r}, case {case_name!r}: the steady solve did not converge "
                f"({iters} Newton iterations); largest scaled residual {r[worst]:.3g} in the "
                f"{self.equation_labels[worst]}{how}{self._likely_cause(p)}",
                residual=float(np.abs(r[worst])))
        y = np.asarray(self.outputs(z, p)).ravel()
        values = {**dict(zip(self.pnames, p)), **dict(zip(self.output_names, y))}
        hot = self._outside_oil_range(values)
        if hot:
            # a root of the equations with the oil's properties held at their edge: the
            # state of no oil at all (a starved or pumpless circuit), not an answer
            raise ConvergenceError(
                f"network {self.net.name!r}, case {case_name!r}: no physical steady state: "
                f"{hot[0]}{f' (and {len(hot) - 1} more nodes)' if len(hot) > 1 else ''}"
                f"{self._likely_cause(p)}", residual=float(np.abs(r).max()))
        return SteadyResult(case_name, dict(zip(self.output_names, y.tolist())), z, p,
                            iters, float(np.abs(r).max()), self.domain_warnings(values))

    def _likely_cause(self, p) -> str:
        """A structural reason for a failed solve, where one is plain: no pump running, or
        oil that does not flow (the hydraulics at frozen temperatures deliver next to nothing,
        so the energy balances downstream divide zero by zero), with the nodes it leaves
        without supply, the valves found shut and the running pumps' shut-off pressures."""
        values = dict(zip(self.pnames, p))
        pumps = self.net.pumps
        if not pumps or any(values[f"{b.name}.speed_rpm"] > 0 for b in pumps):
            return self._no_flow_cause(p, values)
        return (f"; likely cause: no pump runs in this case ({', '.join(b.name for b in pumps)} "
                "at 0 rpm), so nothing drives a flow")

    def _no_flow_cause(self, p, values) -> str:
        z = self.guess(p)
        y = dict(zip(self.output_names, np.asarray(self.outputs(z, p)).ravel()))
        # a branch of parallel paths (a TCV's cooler and bypass) reports each path's flow
        flow = {b.name: y.get(f"{b.name}.flow_m3_s", sum(
            v for k, v in y.items() if k.startswith(f"{b.name}.") and k.endswith(".flow_m3_s")))
            for b in self.net.branches}
        through = {n: 0.0 for n in self.free}
        for b in self.net.branches:
            for n in (b.from_node, b.to_node):
                if n in through:
                    through[n] += abs(flow[b.name])
        idle = self._idle_by_design(values)
        dry = [n for n, q in through.items() if not q >= NO_FLOW_M3_S and n not in idle]
        if not dry:
            return ""
        shut = [(b.name, y[f"{b.name}.opening"]) for b in self.net.branches
                if f"{b.name}.opening" in y and not isinstance(b.element, ReliefValve)
                and y[f"{b.name}.opening"] < 0.01 and b.from_node not in idle]
        heads = []
        for b in self.net.pumps:
            n = values[f"{b.name}.speed_rpm"] / b.element.rated_speed_rpm
            if hasattr(b.element, "a0_m") and n > 0:  # shut-off head a0 n^2 (centrifugal)
                heads.append(f"{b.name} {self.rho_ref * G * b.element.a0_m * n * n / 1e5:.3g} bar")
        msg = (f"; likely cause: no oil flows through node{'s' if len(dry) > 1 else ''} "
               f"{', '.join(repr(n) for n in dry)} (under {NO_FLOW_M3_S * 6e4:g} l/min with the "
               "temperatures frozen), so their temperatures are undefined")
        if shut:
            msg += "; valves shut: " + ", ".join(f"{n!r} (opening {o:.2g})" for n, o in shut)
        if heads:
            msg += "; the running pumps' shut-off pressure: " + ", ".join(heads)
        return msg

    def _idle_by_design(self, values) -> set:
        """The free nodes no oil can reach in this case: behind a stopped pump (a standby one)
        and reached otherwise only against a check or relief valve, or only through such
        nodes. That they carry no flow is the case's design, not a cause of failure."""
        stopped = {b.name for b in self.net.pumps if not values[f"{b.name}.speed_rpm"] > 0}
        fed = {n.name for n in self.net.nodes if n.pressure_Pa is not None}
        grown = True
        while grown:
            grown = False
            for b in self.net.branches:
                if b.name in stopped:
                    continue
                one_way = isinstance(b.element, (CheckValve, ReliefValve, Pump))
                ways = [(b.from_node, b.to_node)] + ([] if one_way else [(b.to_node, b.from_node)])
                for src, dst in ways:
                    if src in fed and dst not in fed:
                        fed.add(dst)
                        grown = True
        return {n for n in self.free if n not in fed}

    def _outside_oil_range(self, values) -> list:
        """The nodes whose temperature lies outside the range where the oil's properties
        hold (``oil.VALID_C``), the farthest outside first, each as a phrase."""
        lo, hi = VALID_C
        out = [(T, n.name) for n in self.net.nodes
               if (T := values.get(f"{n.name}.temperature_C")) is not None and not lo <= T <= hi]
        return [f"node {n!r} at {T:.1f} C, outside the oil's property range [{lo:g}, {hi:g}] C"
                for T, n in sorted(out, key=lambda t: -abs(t[0] - 0.5 * (lo + hi)))]

    def domain_warnings(self, values) -> list:
        """Bearings evaluated outside the training box of their law (where it is known)."""
        out = []
        for b in self.net.bearings:
            el = b.element
            if not isinstance(el, SurrogateBearing) or not el.bounds:
                continue
            for k, (lo, hi) in el.bounds.items():
                v = values.get(f"{b.name}.{k}", el.fixed.get(k))
                if v is not None and not lo <= v <= hi:
                    out.append(f"bearing {b.name!r}: {k} = {v:.6g} outside the training range "
                               f"[{lo:.6g}, {hi:.6g}] of {Path(el.file).name} (extrapolated)")
        return out

    def steady_map(self, outputs, z0) -> ca.Function:
        """A differentiable map parameters -> the named outputs at the steady state (through
        the rootfinder, from the fixed start z0)."""
        p = ca.MX.sym("p", len(self.pnames))
        zs = self.solver(ca.DM(z0), p)
        y = self.outputs(zs, p)
        idx = [self.output_names.index(k) for k in outputs]
        return ca.Function("steady_map", [p], [y[idx]], ["p"], ["y"])


@dataclass
class SteadyResult:
    """Steady state: ``values`` maps output names (``node.pressure_Pa``,
    ``node.temperature_C``, ``branch.flow_m3_s``, ``branch.mass_flow_kg_s``, element and
    bearing outputs ``bearing.key``, ``total.*``) to SI values."""

    case: str
    values: dict
    z: np.ndarray
    p: np.ndarray
    iterations: int
    max_residual: float
    warnings: list

    def __getitem__(self, key):
        return self.values[key]

    def to_dict(self) -> dict:
        return {"case": self.case, "iterations": self.iterations, "max_scaled_residual": self.max_residual,
                "warnings": self.warnings, "values": self.values}


# -- reading the TOML ----------------------------------------------------------------------------
NETWORK = Obj({"name": Str(), "atmospheric_pressure_Pa": Num(gt=0.0, lt=1e7),
               "tol": Num(gt=0.0, lt=1e-2), "max_iter": Int(ge=1, lt=10000),
               "max_time_s": Num(gt=0.0, lt=1e6)},
              defaults={"name": "network", "atmospheric_pressure_Pa": 101325.0, "tol": 1e-10,
                        "max_iter": 100, "max_time_s": 120.0})
NODE, ACCUMULATOR = table_of(Node), table_of(Accumulator)
ENDS = {"name": Str(), "from": Str(), "to": Str()}
BRANCH_KEYS = {"branch": {**ENDS, "type": Str(tuple(ELEMENTS))},
               "bearing": {**ENDS, "model": Str(tuple(BEARINGS))}}
CASE = Obj({"name": Str(), "speed_rpm": field_spec(Bearing, "speed_rpm"),
            "load_N": Either(field_spec(Bearing, "load_N"), Map(field_spec(Bearing, "load_N"))),
            "supply_temperature_C": OIL_C, "set": Map(Num())},
           optional=("name", "speed_rpm", "load_N", "supply_temperature_C", "set"))
_TOP = ("network", "lubricant", "node", "branch", "bearing", "accumulator", "case", "simulate", "optimise")


def load_network(path) -> Network:
    """Read a network TOML file (paths inside relative to it)."""
    path = Path(path)
    data = read_toml(path, "network")
    with in_file(path):
        return make_network(data, path.parent)


def _array(data, key):
    v = data.get(key, [])
    if not isinstance(v, list) or not all(isinstance(t, dict) for t in v):
        raise ConfigError(f"{key}: must be an array of tables ([[{key}]])")
    return v


def _name(name: str, where: str, taken: set) -> str:
    if not name or "." in name or name in taken:
        raise ConfigError(f"{where}.name: must be non-empty, without '.', and unique, got {name!r}")
    taken.add(name)
    return name


def _pressure(v, where, p_atm):
    if v is not None and not v > -p_atm:
        raise ConfigError(f"{where}: must be > -{p_atm:g} (the atmospheric pressure), got {v:g}")
    return v


@interruptible()  # the laws' CasADi functions built: Ctrl-C and SIGTERM held until it returns
def make_network(data: dict, root=Path(".")) -> Network:
    """Build a Network from a TOML-style dict (see the module docstring and docs/network.md)."""
    for k in data:
        if k not in _TOP:
            unknown_key("", k, _TOP, "table")
    top = NETWORK.read(data.get("network"), "network")
    p_atm = top["atmospheric_pressure_Pa"]
    oil = Oil.from_table(data.get("lubricant", "ISO VG32"))
    taken = set()
    nodes = []
    for i, nd in enumerate(_array(data, "node")):
        n = NODE.build(Node, NODE(nd, f"node[{i}]"))
        _name(n.name, f"node[{i}]", taken)
        _pressure(n.pressure_Pa, f"node[{i}].pressure_Pa", p_atm)
        if n.temperature_C is not None and n.pressure_Pa is None:
            raise ConfigError(f"node[{i}].temperature_C: only a node with a fixed pressure_Pa "
                              "(a reservoir) has a fixed temperature")
        nodes.append(n)
    if not any(n.pressure_Pa is not None for n in nodes):
        raise ConfigError("node: at least one node needs a fixed pressure_Pa (a reservoir or drain)")
    node_names = {n.name for n in nodes}
    branches = []
    for key in ("branch", "bearing"):
        kinds, what = (ELEMENTS, "type") if key == "branch" else (BEARINGS, "model")
        for i, bd in enumerate(_array(data, key)):
            where = f"{key}[{i}]"
            bname = _name(Str()(bd.get("name"), f"{where}.name"), where, taken)
            where = f"{key} {bname!r}"
            ends = [Str()(bd.get(e), f"{where}.{e}") for e in ("from", "to")]
            for e, v in zip(("from", "to"), ends):
                if v not in node_names:
                    raise ConfigError(f"{where}.{e}: unknown node {v!r} (nodes: {', '.join(sorted(node_names))})")
            if ends[0] == ends[1]:
                raise ConfigError(f"{where}.to: must differ from 'from' ({ends[0]!r})")
            kind = BRANCH_KEYS[key][what](bd.get(what), f"{where}.{what}")
            el = kinds[kind].read(bd, where, BRANCH_KEYS[key], root=root)
            branches.append(Branch(bname, el, *ends))
    if not any(isinstance(b.element, Bearing) for b in branches):
        raise ConfigError("bearing: the network has no bearing ([[bearing]])")
    _check_connected(nodes, branches)
    accs = []
    for i, ad in enumerate(_array(data, "accumulator")):
        a = ACCUMULATOR.build(Accumulator, ACCUMULATOR(ad, f"accumulator[{i}]"))
        _name(a.name, f"accumulator[{i}]", taken)
        if a.node not in node_names or next(n for n in nodes if n.name == a.node).pressure_Pa is not None:
            raise ConfigError(f"accumulator[{i}].node: must be a node without a fixed pressure, got {a.node!r}")
        accs.append(a)
    net = Network(top["name"], oil, nodes, branches, accs, [], p_atm, top["tol"],
                  top["max_iter"], Path(root), data, top["max_time_s"])
    net.cases = [_case(net, i, cd) for i, cd in enumerate(_array(data, "case"))]
    if len({c.name for c in net.cases}) != len(net.cases):
        raise ConfigError("case: names must be unique")
    return net


def _check_connected(nodes, branches) -> None:
    """Every node on a branch, and every group of connected nodes tied to a fixed pressure
    (else its pressure level, and the Newton matrix, is singular)."""
    group = {n.name: n.name for n in nodes}

    def root(a):
        while group[a] != a:
            group[a] = group[group[a]]
            a = group[a]
        return a

    for b in branches:
        group[root(b.from_node)] = root(b.to_node)
    used = {e for b in branches for e in (b.from_node, b.to_node)}
    for n in nodes:
        if n.name not in used:
            raise ConfigError(f"node {n.name!r}: no branch or bearing connects to it")
    anchored = {root(n.name) for n in nodes if n.pressure_Pa is not None}
    loose = [n.name for n in nodes if root(n.name) not in anchored]
    if loose:
        raise ConfigError(f"node: {', '.join(repr(n) for n in loose)} connect to no node with a "
                          "fixed pressure_Pa (a reservoir or drain), so their pressure is undefined")


def _case(net: Network, i: int, cd: dict) -> Case:
    """Case keys: name, speed_rpm (every bearing), load_N (a number for every bearing or a
    table per bearing), supply_temperature_C (the TCV set-points, else the reservoirs'
    temperatures), and [case.set] with any parameter by name, each in its field's range."""
    where = f"case[{i}]"
    if isinstance(cd, dict) and "name" in cd:
        where = f"case {Str()(cd['name'], f'{where}.name')!r}"
    c = CASE(cd, where)
    name = c.get("name", f"case{i}")
    vals = {}
    bearings = [b.name for b in net.bearings]
    if "speed_rpm" in c:
        vals.update({f"{b}.speed_rpm": c["speed_rpm"] for b in bearings})
    if isinstance(c.get("load_N"), dict):
        for b, v in c["load_N"].items():
            if b not in bearings:
                raise ConfigError(f"{where}.load_N.{b}: unknown bearing (bearings: {', '.join(bearings)})")
            vals[f"{b}.load_N"] = v
    elif "load_N" in c:
        vals.update({f"{b}.load_N": c["load_N"] for b in bearings})
    if "supply_temperature_C" in c:
        tcvs = [b.name for b in net.branches if isinstance(b.element, TemperatureControlValve)]
        keys = [f"{b}.setpoint_C" for b in tcvs] or \
            [f"{n.name}.temperature_C" for n in net.nodes if n.temperature_C is not None]
        vals.update({k: c["supply_temperature_C"] for k in keys})
    for k, v in c.get("set", {}).items():
        vals[k] = net.check_parameter(k, v, f"{where}.set.{k}")
    return Case(name, vals)
