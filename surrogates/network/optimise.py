"""Design optimisation of a lube-oil network with IPOPT: size the bearings' supply restrictors
(orifice diameters) and the set-points over several operating cases.

    minimise    mean over cases of the total pump flow [l/min]  (or the pump power [kW])
    over        the design variables u (bounded; e.g. ``B1.restrictor_diameter_m``,
                ``pcv.setpoint_Pa``) and the network state z_k of every case k
    subject to  the steady network equations  g(z_k, p_k(u)) = 0   for every case
                each bearing's flow          >= its min_flow_l_min
                max_pad_temperature_C        <= its limit   (when the bearing law gives it)
                min_film_thickness_m         >= its limit   (when the bearing law gives it)
                every sump pressure          >= min_sump_pressure_fraction x the bearing's
                                                supply pressure  (when the law gives sumps)
                every surrogate input set by the network inside the law's training box

The last two keep every bearing where its surrogate is claimed valid: a drained sump starves
its pad, where the laws' K and C are not fitted, and outside the box a surrogate extrapolates.
Both are on by default; a plant relaxes them explicitly (``min_sump_pressure_fraction = 0``,
``inside_box = false``), and the report says so. So are the bearings' own limits, the pad
temperature and the minimum film, wherever the law gives them: a bearing's own values, else
``[optimise.limits]``, else ``DEFAULT_LIMITS``; ``relax = [...]`` in ``[optimise.limits]``
drops one, printed as RELAXED, and a law without the output is reported as NOT APPLIED. The full model confirms the optimum
(``verify.verify_optimum``).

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
    min_sump_pressure_fraction = 0.02    # every sump >= 2 % of its bearing's supply pressure
    sump_backoff_fraction = 0.0025       # ... in the surrogate: >= 2 % + 0.25 % (its error)
    pad_temperature_backoff_K = 1.0      # the surrogate's pad temperature <= limit - 1 K and
    film_backoff_fraction = 0.02         # its film >= limit (1 + 2 %): the full model within
    inside_box = true                    # surrogate inputs inside their training box
    verify_flow_tolerance = 0.02         # full-model check: flow within 2 % of the full model,
    verify_coefficient_tolerance = 0.05  # K and C within 5 % of their direct terms
    [optimise.variables]                 # more (or overriding) variables: name = [low, high]
    "pcv.setpoint_Pa" = [2e5, 6e5]
    [optimise.limits]                    # defaults for the bearings that do not set their own
    max_pad_temperature_C = 90.0
    min_film_thickness_m = 2e-5
    relax = ["min_film_thickness_m"]     # limits left out of the problem (reported RELAXED)
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from tpjb.errors import ConfigError, ConvergenceError
from tpjb.interrupts import interruptible
from tpjb.schema import Bool, List, Map, Num, Obj, Pair, Str

from .components import DIAMETER, Q_SCALE, SurrogateBearing

ACTIVE_TOL = 1e-5
MIN_SUMP_PRESSURE_FRACTION = 0.02
# the surrogate's sumps are held above the margin plus this backoff (fraction of the supply
# pressure), so that the full model meets the margin where the constraint is active: twice
# the largest held-out error of the bundled laws' weakest sump (0.124 %, docs/laws.md)
SUMP_BACKOFF_FRACTION = 0.0025
# The bearing limits where neither the bearing nor [optimise.limits] sets one. ASSUMED generic
# design values: babbitted pads are usually held to about 110-120 C at the hottest point
# (tin babbitt softens and creeps above 130 C), and 20 um is a usual minimum-film allowance
# for journals of 100-300 mm against surface finish, misalignment and particles.
DEFAULT_LIMITS = {"max_pad_temperature_C": 110.0, "min_film_thickness_m": 2e-5}
LIMIT_OUTPUTS = tuple(DEFAULT_LIMITS)
LIMIT_NAMES = {"max_pad_temperature_C": "pad temperature", "min_film_thickness_m": "film"}


@dataclass
class OptimisationResult:
    """``variables`` {name: {start, optimum, low, high}} (SI); objective in its unit
    (``objective_unit``); ``constraints`` every inequality with value, limit, slack and
    multiplier; ``active`` the names of the active constraints and bounds; ``verification``
    the re-solve at the optimum; ``validity`` the surrogates' validity constraints applied
    (sump margin, box) and the relaxed ones; ``full_model`` the full-model verification
    (``verify.verify_optimum``) once run."""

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
    validity: dict = field(default_factory=dict)
    full_model: dict | None = None
    start_violations: list = field(default_factory=list)   # the constraints the start breaks

    def to_dict(self) -> dict:
        out = {k: v for k, v in self.__dict__.items() if k not in ("steady", "full_model")}
        if self.full_model is not None:
            out["full_model"] = self.full_model
        return out


LIMITS = Obj({"max_pad_temperature_C": Num(gt=-50.0, lt=300.0),
               "min_film_thickness_m": Num(gt=0.0, lt=1e-2), "relax": List(Str(LIMIT_OUTPUTS))},
              defaults={**DEFAULT_LIMITS, "relax": []})
FRACTION = Num(ge=0.0, lt=0.5)
OPTIMISE = Obj({"cases": List(Str(), 1), "objective": Str(("pump_flow", "pump_power")),
                "variables": Map(Pair()), "diameter_bounds_m": Pair(item=DIAMETER),
                "min_sump_pressure_fraction": FRACTION, "sump_backoff_fraction": FRACTION,
                "pad_temperature_backoff_K": Num(ge=0.0, lt=50.0),
                "film_backoff_fraction": FRACTION, "inside_box": Bool(),
                "verify_flow_tolerance": Num(gt=0.0, lt=1.0),
                "verify_coefficient_tolerance": Num(gt=0.0, lt=1.0), "limits": LIMITS},
               optional=("cases", "variables", "diameter_bounds_m"),
               defaults={"objective": "pump_flow",
                         "min_sump_pressure_fraction": MIN_SUMP_PRESSURE_FRACTION,
                         "sump_backoff_fraction": SUMP_BACKOFF_FRACTION,
                         "pad_temperature_backoff_K": 1.0, "film_backoff_fraction": 0.02,
                         "inside_box": True, "verify_flow_tolerance": 0.02,
                         "verify_coefficient_tolerance": 0.05, "limits": LIMITS.read({}, "")})


def _setup(net, cases, variables, objective):
    t = OPTIMISE.read(net.raw.get("optimise"), "optimise")
    names = cases if cases is not None else t.get("cases", [c.name for c in net.cases])
    if not isinstance(names, list) or not names:
        raise ConfigError("optimise.cases: must be a non-empty list of case names")
    cs = [net.case(n) for n in names]
    obj = objective or t["objective"]
    params = net.parameters
    if variables is None:
        variables = {}
        if "variables" not in t or "diameter_bounds_m" in t:
            lohi = t.get("diameter_bounds_m", [5e-4, 5e-2])
            for b in net.bearings:
                if b.element.sizing_parameter is None:
                    raise ConfigError(f"optimise: bearing {b.name!r} has no orifice to size (give it "
                                      "restrictor_diameter_m, or list optimise.variables)")
                variables[f"{b.name}.{b.element.sizing_parameter}"] = tuple(lohi)
        variables.update({k: tuple(v) for k, v in t.get("variables", {}).items()})
    for k, (lo, hi) in variables.items():
        if k not in params:
            raise ConfigError(f"optimise.variables.{k}: unknown parameter (parameters: {', '.join(params)})")
        for i, x in enumerate((lo, hi)):  # each bound in the parameter's own range
            net.check_parameter(k, x, f"optimise.variables.{k}[{i}]")
        if not lo < hi:
            raise ConfigError(f"optimise.variables.{k}: low must be < high, got [{lo:g}, {hi:g}]")
    validity = {k: t[k] for k in ("min_sump_pressure_fraction", "sump_backoff_fraction",
                                  "pad_temperature_backoff_K", "film_backoff_fraction",
                                  "inside_box")}
    validity["tolerances"] = {"flow": t["verify_flow_tolerance"],
                              "coefficients": t["verify_coefficient_tolerance"]}
    lt = t["limits"]
    relax, defaults = lt["relax"], {k: lt[k] for k in LIMIT_OUTPUTS}
    limits = {}
    for b in net.bearings:
        own = {"max_pad_temperature_C": b.element.max_pad_temperature_C,
               "min_film_thickness_m": b.element.min_film_thickness_m}
        limits[b.name] = {k: None if k in relax else (own[k] if own[k] is not None else defaults[k])
                          for k in LIMIT_OUTPUTS}
    validity["limits"], validity["relaxed_limits"] = limits, list(relax)
    return cs, variables, obj, limits, validity


def _validity_specs(b, case_name, p_case, asm, out_idx, validity, variables) -> list:
    """The validity constraints of surrogate bearing ``b`` in a case (parameter vector
    ``p_case``) as (output key, sense,
    limit, unit factor, unit name) rows: each sump's pressure fraction of the supply pressure
    above the margin, and each law input the network solves for (the supply pressure and
    temperature) inside the training box. The inputs a case fixes (speed, load, the
    ``[bearing.fixed]`` values) cannot move: one outside the box is refused here."""
    el, specs = b.element, []
    margin = validity["min_sump_pressure_fraction"]
    sumps = sorted(k.split(".", 1)[1] for k in out_idx
                   if k.startswith(f"{b.name}.sump") and k.endswith("_fraction"))
    if margin > 0:
        specs += [(k, ">=", margin + validity["sump_backoff_fraction"], 0.01, "% of supply")
                  for k in sumps]
    if not (validity["inside_box"] and el.bounds):
        return specs
    values = {**el.fixed, **{k.split(".", 1)[1]: v for k, v in
                             zip(asm.pnames, p_case) if k.startswith(f"{b.name}.")}}
    for k, (lo, hi) in el.bounds.items():
        if f"{b.name}.{k}" in out_idx:  # solved by the network: a constraint
            unit, uname = (1e5, "bar") if k.endswith("_Pa") else (1.0, "C") if k.endswith("_C") \
                else (hi - lo, f"x {hi - lo:g}")
            specs += [(k, ">=", lo, unit, uname), (k, "<=", hi, unit, uname)]
        elif f"{b.name}.{k}" in variables:
            vlo, vhi = variables[f"{b.name}.{k}"]
            if vlo < lo or vhi > hi:
                raise ConfigError(f"optimise.variables.{b.name}.{k}: [{vlo:g}, {vhi:g}] reaches "
                                  f"outside the training box [{lo:g}, {hi:g}] of {b.name}'s "
                                  "surrogate (narrow it, or set optimise.inside_box = false)")
        elif k in values and not lo <= values[k] <= hi:
            raise ConfigError(f"optimise: bearing {b.name!r} in case {case_name!r}: {k} = "
                              f"{values[k]:g} outside the training box [{lo:g}, {hi:g}] of its "
                              "surrogate (change the case, or set optimise.inside_box = false "
                              "to extrapolate)")
    return specs


@interruptible()  # CasADi throughout: Ctrl-C and SIGTERM held until it returns
def optimise(net, cases=None, variables=None, objective=None, ipopt_options=None,
             validity=None) -> OptimisationResult:
    """Solve the design problem of the module docstring; arguments left None come from the
    TOML's ``[optimise]`` table (``variables`` {name: (low, high)}, ``validity``
    {min_sump_pressure_fraction, inside_box})."""
    cs, variables, obj, limits, toml_validity = _setup(net, cases, variables, objective)
    validity = {**toml_validity, **(validity or {})}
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
            # a surrogate is held inside its limits by the verification's tolerances, so that
            # the full model meets them where the constraint is active
            T_max, h_min = (limits[b.name][k] for k in LIMIT_OUTPUTS)
            if T_max is not None and f"{b.name}.max_pad_temperature_C" in out_idx:
                specs.append(("max_pad_temperature_C", "<=",
                              T_max - validity["pad_temperature_backoff_K"], 1.0, "C"))
            if h_min is not None and f"{b.name}.min_film_thickness_m" in out_idx:
                specs.append(("min_film_thickness_m", ">=",
                              h_min * (1.0 + validity["film_backoff_fraction"]), 1e-6, "um"))
            if isinstance(el, SurrogateBearing):
                specs += _validity_specs(b, c.name, b0, asm, out_idx, validity, variables)
            for key, sense, limit, unit, uname in specs:
                if key == "flow_l_min" and limit <= 0:
                    continue
                g.append(y[out_idx[f"{b.name}.{key}"]] / unit)
                g_lo.append(limit / unit if sense == ">=" else -np.inf)
                g_hi.append(np.inf if sense == ">=" else limit / unit)
                shown = f"{limit:g}" if unit == 1.0 else f"{limit / unit:g} {uname}"
                cons.append({"name": f"{b.name}.{key} {sense} {shown} [{c.name}]", "unit": uname,
                             "sense": sense, "limit_scaled": limit / unit, "unit_factor": unit})
    w = ca.vertcat(u, *zs)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
            "ipopt.bound_relax_factor": 0.0,
            "ipopt.max_iter": 500, "ipopt.max_wall_time": float(net.max_time_s),
            **(ipopt_options or {})}
    n_eq = len(cs) * asm.nz
    g_lo, g_hi = [0.0] * n_eq + g_lo, [0.0] * n_eq + g_hi   # the network equations first
    solver = ca.nlpsol("design", "ipopt", {"x": w, "f": f, "g": ca.vertcat(*eq, *g)}, opts)
    ff = ca.Function("f", [w], [f])
    gf = ca.Function("g", [w], [ca.vertcat(*g)])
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
        raise ConvergenceError(_failure(st, sol, cons, n_eq))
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
                              [c.name for c in cs], steady, _validity_summary(net, validity),
                              start_violations=_violations(cons, np.asarray(gf(w0)).ravel()))


def _violations(cons, values) -> list:
    """The constraints that ``values`` (in the constraints' units) break, by how much, worst
    first."""
    out = []
    for c, v in zip(cons, values):
        viol = c["limit_scaled"] - v if c["sense"] == ">=" else v - c["limit_scaled"]
        if viol > ACTIVE_TOL:
            out.append({"name": c["name"], "value": float(v), "limit": c["limit_scaled"],
                        "unit": c["unit"], "violation": float(viol)})
    return sorted(out, key=lambda x: -x["violation"] / max(abs(x["limit"]), 1e-300))


def _failure(st, sol, cons, n_eq) -> str:
    """IPOPT's failure as one line; where the problem is infeasible, the constraints the last
    iterate violates most (so the plant engineer sees which requirement cannot be met)."""
    gv = np.asarray(sol["g"]).ravel()
    status = st["return_status"]
    if status == "Maximum_WallTime_Exceeded":
        status += " of the wall-time budget [network] max_time_s"
    msg = (f"optimise: IPOPT did not converge ({status}, {st['iter_count']} "
           f"iterations; network equations residual {np.abs(gv[:n_eq]).max():.2e})")
    viol = [(c["limit_scaled"] - v if c["sense"] == ">=" else v - c["limit_scaled"], c, v)
            for c, v in zip(cons, gv[n_eq:])]
    worst = sorted((x for x in viol if x[0] > 1e-6), key=lambda x: -x[0])[:3]
    if worst:
        msg += "; violated at the last iterate: " + "; ".join(
            f"{c['name']} (value {v:.4g} {c['unit']})" for _, c, v in worst)
    return msg


def _validity_summary(net, validity) -> dict:
    """What the surrogates' validity constraints were, which a plant relaxed, and which
    bearings could not carry one (a surrogate without sump outputs or a known box)."""
    bearings = [b for b in net.bearings if isinstance(b.element, SurrogateBearing)]
    outputs = set(net.assembly.output_names)
    relaxed = []
    if bearings and validity["min_sump_pressure_fraction"] == 0:
        relaxed.append("sump margin (min_sump_pressure_fraction = 0)")
    if bearings and not validity["inside_box"]:
        relaxed.append("training box (inside_box = false)")
    relaxed += [f"{LIMIT_NAMES[k]} limit (optimise.limits.relax)"
                for k in validity.get("relaxed_limits", [])]
    no_sumps = [b.name for b in bearings if f"{b.name}.sump1_fraction" not in outputs]
    no_box = [b.name for b in bearings if not b.element.bounds]
    unchecked = ([f"no sump outputs, no margin: {', '.join(no_sumps)}"] if no_sumps else []) + \
        ([f"no training box known: {', '.join(no_box)}"] if no_box else [])
    for k in LIMIT_OUTPUTS:
        if k in validity.get("relaxed_limits", []):
            continue
        lacking = [b.name for b in bearings if f"{b.name}.{k}" not in outputs]
        if lacking:
            unchecked.append(f"no {k} output, no {LIMIT_NAMES[k]} limit: {', '.join(lacking)}")
    return {**validity, "surrogate_bearings": [b.name for b in bearings], "relaxed": relaxed,
            "unconstrained": unchecked}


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
            "pump_flow_l_min": {r.case: r.values["total.pump_flow_m3_s"] / Q_SCALE for r in results},
            "warnings": [f"[{r.case}] {w}" for r in results for w in r.warnings]}, results


# -- writing the optimised plant ---------------------------------------------------------------
_ARRAYS = ("node", "branch", "bearing")
_PATH_KEYS = ("file", "case")   # a bearing's law and full-model case, relative to the file
HEADER_MARK = "# Optimised by `tpjb network optimise"


def check_writable_optimum(net, variables) -> None:
    """Refuse, before the optimisation, an optimum that the plant file cannot carry: a design
    variable that an optimised case sets itself ([case.set] or a case-wide value) would
    override the written optimum when the file is solved."""
    cs, variables, *_ = _setup(net, None, variables, None)
    for c in cs:
        for k in variables:
            if k in c.values:
                raise ConfigError(f"--out: case {c.name!r} sets the design variable {k!r} itself, "
                                  "so the plant file cannot carry its optimum (remove it from the case)")


def optimum_toml(text: str, values: dict, header: list, src_dir, out_dir) -> str:
    """The plant file's ``text`` with each ``values`` {component.key: value} written in place
    (at the value's position in the component's table or sub-table, its comment kept; a key
    the file leaves at its default is added under the component's name), ``header`` lines
    as comments on top, and the bearings' relative paths re-based from ``src_dir`` to
    ``out_dir``."""
    import os
    import re
    from pathlib import Path

    lines = text.splitlines(keepends=True)
    if lines and lines[0].startswith(HEADER_MARK):   # a plant optimised before: a new header
        lines = lines[next(i for i, x in enumerate(lines) if "full-model verification:" in x) + 1:]
    key_re = re.compile(r'^(\s*)("?)([A-Za-z0-9_.\-]+)\2(\s*=\s*)([^#\r\n]*?)([ \t]*(?:#[^\r\n]*)?)(\r?\n?)$')
    owner, elements = None, []   # per [[node]] / [[branch]] / [[bearing]]: name, key lines
    for i, line in enumerate(lines):
        head = re.match(r"^\s*(\[\[?)\s*([A-Za-z0-9_.]+)\s*\]", line)
        if head:
            name = head.group(2)
            if head.group(1) == "[[" and name in _ARRAYS:
                owner = {"array": name, "name": None, "keys": {}, "name_line": None}
                elements.append(owner)
            elif not (owner and name.startswith(owner["array"] + ".")):
                owner = None   # a top-level table: [case.set] and the like are not components
            continue
        m = key_re.match(line)
        if owner is None or not m:
            continue
        key = m.group(3)
        if key == "name" and owner["name"] is None:
            owner["name"], owner["name_line"] = m.group(5).strip().strip('"\''), i
        owner["keys"].setdefault(key, i)

    def value(line, new):
        m = key_re.match(line)
        comment = m.group(6).lstrip()
        # the comment stays in its column where the new value leaves room for it
        gap = " " * max(1, len(m.group(5)) + len(m.group(6)) - len(comment) - len(new)) if comment else ""
        return f"{m.group(1)}{m.group(2)}{m.group(3)}{m.group(2)}{m.group(4)}{new}{gap}{comment}" \
               f"{m.group(7)}"

    added = {}
    by_name = {e["name"]: e for e in elements}
    for k, v in values.items():
        comp, key = k.split(".", 1)
        e = by_name[comp]
        num = f"{v:.10g}"
        num = num if any(c in num for c in ".en") else num + ".0"
        if key in e["keys"]:
            lines[e["keys"][key]] = value(lines[e["keys"][key]], num)
        else:
            indent = re.match(r"^\s*", lines[e["name_line"]]).group(0)
            added.setdefault(e["name_line"], []).append(f"{indent}{key} = {num}\n")
    for e in elements:
        if e["array"] != "bearing":
            continue
        for key in _PATH_KEYS:
            if key in e["keys"]:
                i = e["keys"][key]
                rel = key_re.match(lines[i]).group(5).strip().strip('"\'')
                target = (Path(src_dir) / rel).resolve()
                try:
                    new = os.path.relpath(target, Path(out_dir).resolve())
                except ValueError:   # another drive (Windows): no relative path
                    new = str(target)
                lines[i] = value(lines[i], f'"{Path(new).as_posix()}"')
    out = []
    for i, line in enumerate(lines):
        out.append(line)
        out += added.get(i, [])
    return "".join(f"# {h}\n" for h in header) + "".join(out)


def optimum_header(res, src) -> list:
    """The written plant's header: where the optimum comes from, its objective and the
    full-model verification's result."""
    fm = res.full_model
    if fm is None:
        verdict = "NOT run (--no-verify): the surrogates' optimum is unchecked"
    elif not fm.get("surrogate_bearings"):
        verdict = "nothing to verify (ideal-orifice bearings are their own model)"
    elif fm["passed"]:
        verdict = f"confirmed ({fm['runs']} full-model runs)"
    else:
        verdict = f"NOT confirmed: {fm['failures'][0]}" + (
            f" (and {len(fm['failures']) - 1} more)" if len(fm["failures"]) > 1 else "")
    return [f"{HEADER_MARK[2:]} {src}` over cases {', '.join(res.cases)}:",
            f"  {res.objective} (mean over cases) {res.objective_start:.4f} -> "
            f"{res.objective_optimum:.4f} {res.objective_unit} (IPOPT {res.ipopt_status});",
            "  " + ", ".join(f"{k} = {v['optimum']:.6g}" for k, v in res.variables.items()) + ";",
            f"  full-model verification: {verdict}."]
