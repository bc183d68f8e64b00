"""Design optimisation of a lube-oil network with IPOPT: size the bearings' supply restrictors
(orifice diameters) and the set-points over several operating cases.

    minimise    mean over cases of the total pump flow [l/min]  (or the pump power [kW])
    over        the design variables u (bounded; e.g. ``B1.restrictor_diameter_m``,
                ``pcv.setpoint_Pa``) and the network state z_k of every case k
    subject to  the steady network equations  g(z_k, p_k(u)) = 0   for every case
                each bearing's flow          >= its min_flow_l_min
                max_pad_temperature_C        <= its limit   (when the bearing law gives it)
                min_film_thickness_m         >= its limit   (when the bearing law gives it)

The network equations are constraints of one NLP (simultaneous approach: IPOPT sees them and
their exact second derivatives), started from the rootfinder's steady solutions at the
starting design. The optimum is then verified by re-solving every case with the rootfinder
from the default start. Constraints with a slack below ``ACTIVE_TOL`` (in their unit: l/min,
K, um) or a bound hit by its variable are reported as active, with their multipliers.

TOML::

    [optimise]
    cases = ["cold", "design", "hot"]    # default: all cases
    objective = "pump_flow"              # or "pump_power"
    diameter_bounds_m = [1e-3, 8e-3]     # every bearing's sizing diameter (the default
                                         # variables when there is no [variables] table)
    [optimise.variables]                 # more (or overriding) variables: name = [low, high]
    "pcv.setpoint_Pa" = [2e5, 6e5]
    [optimise.limits]                    # defaults for the bearings that do not set their own
    max_pad_temperature_C = 90.0
    min_film_thickness_m = 2e-5
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from tpjb.fullmodel.errors import ConfigError, ConvergenceError, check_number

from .components import Q_SCALE, Table

ACTIVE_TOL = 1e-5


@dataclass
class OptimisationResult:
    """``variables`` {name: {start, optimum, low, high}} (SI); objective in its unit
    (``objective_unit``); ``constraints`` every inequality with value, limit, slack and
    multiplier; ``active`` the names of the active constraints and bounds; ``verification``
    the re-solve at the optimum."""

    objective: str
    objective_unit: str
    objective_start: float
    objective_optimum: float
    variables: dict
    constraints: list
    active: list
    verification: dict
    ipopt_status: str
    iterations: int
    build_time_s: float
    solve_time_s: float
    cases: list = field(default_factory=list)
    steady: list = field(default_factory=list)   # SteadyResult per case at the optimum

    def to_dict(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "steady"}


def _setup(net, cases, variables, objective):
    t = Table(net.raw.get("optimise", {}), "optimise")
    names = cases if cases is not None else t.data.get("cases", [c.name for c in net.cases])
    t.used.add("cases")
    if not isinstance(names, list) or not names:
        raise ConfigError("optimise.cases: must be a non-empty list of case names")
    cs = [net.case(n) for n in names]
    obj = objective or t.str("objective", "pump_flow", ["pump_flow", "pump_power"])
    params = net.parameters
    if variables is None:
        vt = t.sub("variables")
        variables = {}
        if vt is None or "diameter_bounds_m" in t.data:
            lohi = t.data.get("diameter_bounds_m", [5e-4, 5e-2])
            t.used.add("diameter_bounds_m")
            if not (isinstance(lohi, list) and len(lohi) == 2):
                raise ConfigError("optimise.diameter_bounds_m: must be [low, high] in m")
            lohi = [check_number(x, "optimise.diameter_bounds_m", 0.0, 1.0) for x in lohi]
            for b in net.bearings:
                if b.element.sizing_parameter is None:
                    raise ConfigError(f"optimise: bearing {b.name!r} has no orifice to size (give it "
                                      "restrictor_diameter_m, or list optimise.variables)")
                variables[f"{b.name}.{b.element.sizing_parameter}"] = tuple(lohi)
        for k, v in ({} if vt is None else vt.data).items():
            if not (isinstance(v, list) and len(v) == 2):
                raise ConfigError(f"optimise.variables.{k}: must be [low, high]")
            variables[k] = tuple(check_number(x, f"optimise.variables.{k}") for x in v)
    for k, (lo, hi) in variables.items():
        if k not in params:
            raise ConfigError(f"optimise.variables.{k}: unknown parameter (parameters: {', '.join(params)})")
        if not lo < hi:
            raise ConfigError(f"optimise.variables.{k}: low must be < high, got [{lo:g}, {hi:g}]")
    lt = t.sub("limits") or Table({}, "optimise.limits")
    limits = {"max_pad_temperature_C": lt.data.get("max_pad_temperature_C"),
              "min_film_thickness_m": lt.data.get("min_film_thickness_m")}
    for k, v in limits.items():
        if v is not None:
            lt.num(k, lo=0.0)
    lt.done()
    t.done()
    return cs, variables, obj, limits


def optimise(net, cases=None, variables=None, objective=None, ipopt_options=None) -> OptimisationResult:
    """Solve the design problem of the module docstring; arguments left None come from the
    TOML's ``[optimise]`` table (``variables`` {name: (low, high)})."""
    cs, variables, obj, limits = _setup(net, cases, variables, objective)
    t0 = time.perf_counter()
    asm = net.assembly
    vnames = list(variables)
    lo = np.array([variables[k][0] for k in vnames])
    hi = np.array([variables[k][1] for k in vnames])
    scale = np.maximum(np.abs(lo), np.abs(hi))
    iv = [asm.pnames.index(k) for k in vnames]
    base = [net.parameter_vector(c) for c in cs]
    u_start = np.clip(base[0][iv], lo, hi)
    u = ca.SX.sym("u", len(vnames))
    zs = [ca.SX.sym(f"z_{c.name}", asm.nz) for c in cs]
    out_idx = {k: i for i, k in enumerate(asm.output_names)}
    eq, g, g_lo, g_hi, cons = [], [], [], [], []
    f = 0
    for c, b0, z in zip(cs, base, zs):
        pk = [ca.SX(v) for v in b0]
        for j, i in enumerate(iv):
            pk[i] = u[j] * scale[j]
        pk = ca.vertcat(*pk)
        eq.append(asm.residual(z, pk))
        y = asm.outputs(z, pk)
        f = f + (y[out_idx["total.pump_flow_m3_s"]] / Q_SCALE if obj == "pump_flow"
                 else y[out_idx["total.pump_power_W"]] / 1e3) / len(cs)
        for b in net.bearings:
            el = b.element
            specs = [("flow_l_min", ">=", el.min_flow_l_min, 1.0, "l/min")]
            T_max = el.max_pad_temperature_C if el.max_pad_temperature_C is not None else limits["max_pad_temperature_C"]
            h_min = el.min_film_thickness_m if el.min_film_thickness_m is not None else limits["min_film_thickness_m"]
            if T_max is not None and f"{b.name}.max_pad_temperature_C" in out_idx:
                specs.append(("max_pad_temperature_C", "<=", T_max, 1.0, "C"))
            if h_min is not None and f"{b.name}.min_film_thickness_m" in out_idx:
                specs.append(("min_film_thickness_m", ">=", h_min, 1e-6, "um"))
            for key, sense, limit, unit, uname in specs:
                if key == "flow_l_min" and limit <= 0:
                    continue
                g.append(y[out_idx[f"{b.name}.{key}"]] / unit)
                g_lo.append(limit / unit if sense == ">=" else -np.inf)
                g_hi.append(np.inf if sense == ">=" else limit / unit)
                cons.append({"name": f"{b.name}.{key} {sense} {limit:g} [{c.name}]", "unit": uname,
                             "sense": sense, "limit_scaled": limit / unit, "unit_factor": unit})
    w = ca.vertcat(u, *zs)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
            "ipopt.bound_relax_factor": 0.0,
            "ipopt.max_iter": 500, **(ipopt_options or {})}
    n_eq = len(cs) * asm.nz
    g_lo, g_hi = [0.0] * n_eq + g_lo, [0.0] * n_eq + g_hi   # the network equations first
    solver = ca.nlpsol("design", "ipopt", {"x": w, "f": f, "g": ca.vertcat(*eq, *g)}, opts)
    ff = ca.Function("f", [w], [f])
    build = time.perf_counter() - t0
    # start: the starting design and its steady states (rootfinder)
    starts = []
    for c, b0 in zip(cs, base):
        p0 = b0.copy()
        p0[iv] = u_start
        starts.append(asm.solve(p0, None, c.name).z)
    w0 = np.concatenate([u_start / scale] + starts)
    lbw = np.concatenate([lo / scale] + [-np.inf * np.ones(asm.nz)] * len(cs))
    ubw = np.concatenate([hi / scale] + [np.inf * np.ones(asm.nz)] * len(cs))
    t1 = time.perf_counter()
    sol = solver(x0=w0, lbx=lbw, ubx=ubw, lbg=np.array(g_lo), ubg=np.array(g_hi))
    solve = time.perf_counter() - t1
    st = solver.stats()
    if not st["success"]:
        raise ConvergenceError(f"optimise: IPOPT did not converge ({st['return_status']}, "
                               f"{st['iter_count']} iterations)")
    wopt = np.asarray(sol["x"]).ravel()
    u_opt = wopt[:len(vnames)] * scale
    gv = np.asarray(sol["g"]).ravel()[n_eq:]
    lam_g = np.asarray(sol["lam_g"]).ravel()[n_eq:]
    lam_x = np.asarray(sol["lam_x"]).ravel()[:len(vnames)]
    constraints, active = [], []
    for cdef, v, lam in zip(cons, gv, lam_g):
        slack = v - cdef["limit_scaled"] if cdef["sense"] == ">=" else cdef["limit_scaled"] - v
        item = {"name": cdef["name"], "value": float(v), "limit": cdef["limit_scaled"],
                "unit": cdef["unit"], "slack": float(slack), "multiplier": float(lam)}
        constraints.append(item)
        if slack <= ACTIVE_TOL:
            active.append(cdef["name"])
    var_out = {}
    for j, k in enumerate(vnames):
        var_out[k] = {"start": float(u_start[j]), "optimum": float(u_opt[j]), "low": float(lo[j]),
                      "high": float(hi[j]), "multiplier": float(lam_x[j])}
        for side, bound in (("low", lo[j]), ("high", hi[j])):
            if abs(u_opt[j] - bound) <= ACTIVE_TOL * scale[j]:
                active.append(f"{k} at its {side} bound {bound:g}")
    verification, steady = _verify(net, cs, base, iv, u_opt, wopt, cons)
    return OptimisationResult(obj, "l/min" if obj == "pump_flow" else "kW",
                              float(ff(w0)), float(sol["f"]), var_out, constraints, active,
                              verification, st["return_status"], int(st["iter_count"]), build, solve,
                              [c.name for c in cs], steady)


def _verify(net, cs, base, iv, u_opt, wopt, cons):
    """Re-solve every case at the optimum with the rootfinder (default start) and re-check
    the constraints on those solutions."""
    asm = net.assembly
    nu = len(iv)
    worst_state, worst_violation, results = 0.0, 0.0, []
    for k, (c, b0) in enumerate(zip(cs, base)):
        p = b0.copy()
        p[iv] = u_opt
        r = asm.solve(p, None, c.name)
        results.append(r)
        z_nlp = wopt[nu + k * asm.nz: nu + (k + 1) * asm.nz]
        worst_state = max(worst_state, float(np.abs(r.z - z_nlp).max()))
    for cdef in cons:
        name = cdef["name"]
        case = name[name.rindex("[") + 1:-1]
        key = name.split(" ")[0]
        r = results[[c.name for c in cs].index(case)]
        v = r.values[key] / cdef["unit_factor"]
        viol = cdef["limit_scaled"] - v if cdef["sense"] == ">=" else v - cdef["limit_scaled"]
        worst_violation = max(worst_violation, viol)
    return {"max_state_difference_scaled": worst_state, "max_constraint_violation": worst_violation,
            "pump_flow_l_min": {r.case: r.values["total.pump_flow_m3_s"] / Q_SCALE for r in results}}, results
