"""Adaptive refinement: full-model runs where a network optimum goes, until the full model
confirms it.

One iteration::

    fit BearingLaws on the store  ->  optimise the network with them  ->  verify the optimum
    with the full model (workflows.verify) ->  confirmed: done;  run budget spent: stop;
    else append new points to the store's design, run them, and iterate

The bearings refined are the network's surrogate bearings whose law is a laws ``.json`` and
whose full-model case (``[[bearing]] case = FILE``) is the space's base case (with its fixed
values); the others keep their files. The new points of an iteration, at most
``per_iteration``:

1. the verified operating points (each optimised case x refined bearing, in the space's
   parameters, clipped into its box; points within ``DUPLICATE_UNIT`` of each other or of a
   run already in the store are one): where the optimiser went;
2. then where the laws are least sure near the optimum: candidates perturb each verified point
   in the inputs the network solves for (supply pressure and temperature: the optimiser moves
   them) by up to ``RADIUS_UNIT`` of the box; a committee of ``COMMITTEE`` laws, each fitted
   without one fifth of the runs, predicts them, and those with the largest spread of the
   supply flow, the sump pressure fractions and K, C (each in units of its verification
   tolerance) are taken, at least ``SPACING_UNIT`` apart.

Where the optimiser finds no optimum with the current laws (infeasible, say), the centres are
the operating points of the starting design instead: the laws may be what is wrong.

Every run goes into the store through ``training.runner.run`` (a local pool or a Dask
cluster, as ``tpjb train run``), so a crash loses no finished run, and a second refinement on
the same store resumes it: it completes the pending runs, then iterates from what is there.
A scheduler lost between two batches (during a fit) stops it as one lost during a batch does.
Between two batches the store is not held: another run into it would be refused only while a
batch runs.
"""

from __future__ import annotations

import copy
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.stats import qmc

from tpjb.errors import ConfigError, ConvergenceError
from tpjb.schema import read_toml
from tpjb.training.store import Store

DUPLICATE_UNIT = 1e-3   # max-norm distance in the unit cube below which two points are one
RADIUS_UNIT = 0.1       # half-width of the candidate box around each centre (unit cube)
SPACING_UNIT = 0.02     # committee points at least this far apart (max norm, unit cube)
CANDIDATES = 64         # candidates per centre
COMMITTEE = 5           # members, each fitted without one fifth of the runs


@dataclass
class Refinement:
    """``passed``: the last optimum confirmed by the full model; ``history`` one dict per
    iteration; ``full_model`` the last verification (None without an optimum); ``runs`` the
    full-model runs in the store, ``verification_runs`` those of the verifications;
    ``stopped`` why it ended unconfirmed ("" when confirmed); ``early``: a batch of runs
    stopped before its end (a worker died, Ctrl-C) or its scheduler was lost between two
    batches, its finished runs kept."""

    passed: bool
    history: list
    full_model: dict | None
    laws: str
    runs: int
    verification_runs: int
    wall_s: float
    stopped: str = ""
    early: bool = False
    optimum: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return dict(self.__dict__)


# -- the network and its refined bearings ------------------------------------------------------
def refined_bearings(raw: dict, root: Path, space) -> list[int]:
    """Indices in ``raw["bearing"]`` of the surrogate bearings with a laws ``.json`` whose
    full-model case is the space's base case (its fixed values applied)."""
    base = space.case_dict({})
    out = []
    for i, b in enumerate(raw.get("bearing", [])):
        if not (isinstance(b, dict) and b.get("model") == "surrogate"
                and str(b.get("file", "")).lower().endswith(".json") and "case" in b):
            continue
        if read_toml(Path(root) / b["case"], f"bearing {b.get('name')!r}.case") == base:
            out.append(i)
    if not out:
        raise ConfigError("refine: no [[bearing]] of the network to refine: none is a surrogate "
                          "with a laws .json file whose full-model case (case = FILE) is the "
                          "space's base case")
    return out


@dataclass
class Target:
    """The network whose optimum is refined: its TOML mapping, the folder its paths are
    relative to, and the indices in ``raw["bearing"]`` of the bearings refined."""

    raw: dict
    root: Path
    indices: list

    @property
    def names(self) -> list[str]:
        return [self.raw["bearing"][i].get("name") for i in self.indices]

    def network(self, laws_path):
        """The network with the refined bearings pointed at the laws file ``laws_path``."""
        from tpjb.surrogates.network.network import make_network

        d = copy.deepcopy(self.raw)
        for i in self.indices:
            d["bearing"][i]["file"] = str(Path(laws_path).resolve())
        return make_network(d, self.root)


def target(network, space, root=None) -> Target:
    """The ``Target`` of a network TOML file, or of its mapping (paths relative to ``root``)."""
    if isinstance(network, dict):  # e.g. a plant with a margin relaxed for a study
        raw, root = network, Path(root if root is not None else ".")
    else:
        raw, root = read_toml(Path(network), "network"), Path(network).parent
    return Target(raw, root, refined_bearings(raw, root, space))


def fit_and_verify(store, tgt: Target, laws_path) -> tuple:
    """Fit BearingLaws on ``store``, save them to ``laws_path``, optimise the network with
    them and verify the optimum with the full model: (the iteration's record, the
    verification or None where the optimiser found no optimum, the network). The record
    holds the runs fitted on, the fit's warnings (lowered degrees), the objective, the worst
    errors, the lowest full-model sump fraction, ``passed``, the failures, the optimum (design
    variables) and the operating points verified ({case: {bearing: point}})."""
    from tpjb.surrogates.laws.bearing import BearingLaws
    from tpjb.surrogates.network.optimise import optimise
    from .verify import verify_optimum

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        laws = BearingLaws().fit(store)
    laws.save(laws_path)
    net = tgt.network(laws_path)
    h = {"fitted_on": int(laws.provenance_["n_samples"]),
         "fit_warnings": [str(w.message) for w in caught], "objective": None,
         "objective_unit": None, "worst_flow_error": None, "worst_coefficient_error": None,
         "min_sump_fraction": None, "passed": False, "failures": [], "optimum": {},
         "points": {}, "verification_runs": 0}
    try:
        res = optimise(net)
    except ConvergenceError as e:
        h["failures"] = [str(e)]
        return h, None, net
    verification = verify_optimum(net, res)
    h.update(objective=res.objective_optimum, objective_unit=res.objective_unit,
             passed=verification["passed"], failures=verification["failures"],
             optimum={k: v["optimum"] for k, v in res.variables.items()},
             points={c: {b: e["point"] for b, e in bs.items()}
                     for c, bs in verification["cases"].items()},
             verification_runs=verification["runs"], **summary(verification))
    return h, verification, net


def optimised_cases(net) -> list[str]:
    """The cases ``[optimise]`` names (default: every case, or the TOML's values)."""
    names = net.raw.get("optimise", {}).get("cases")
    if isinstance(names, list) and names:
        return names
    return [c.name for c in net.cases] or ["default"]


def solved_axes(net, space, names: list[str]) -> list[int]:
    """Indices of the space's parameters that the network solves for at the bearings
    ``names`` (supply pressure and temperature): the ones an optimiser moves. All of them
    where the network solves for none."""
    outs = set(net.assembly.output_names)
    axes = [k for k, p in enumerate(space.names) if any(f"{b}.{p}" in outs for b in names)]
    return axes or list(range(len(space.names)))


# -- points ------------------------------------------------------------------------------------
def verified_points(verification: dict, space, names: list[str]) -> np.ndarray:
    """The operating points of the verification (cases x bearings ``names``) in the unit cube
    of ``space``, clipped into the box, in case order."""
    from tpjb.training.design import to_unit

    rows = []
    for bearings in verification["cases"].values():
        for b in names:
            if b in bearings:
                pt = bearings[b]["point"]
                rows.append([float(np.clip(pt[p.name], p.low, p.high)) for p in space.parameters])
    return to_unit(space, np.array(rows, float).reshape(-1, len(space.names)), "refine")


def start_points(net, space, names: list[str]) -> np.ndarray:
    """The refined bearings' operating points at the starting design (the TOML's values) in
    each optimised case, in the unit cube: the centres when there is no optimum."""
    from tpjb.training.design import to_unit
    from .verify import _input

    rows = []
    for cname in optimised_cases(net):
        r = net.solve(net.case(cname))
        for b in (x for x in net.bearings if x.name in names):
            rows.append([float(np.clip(_input(net, r, b, p.name), p.low, p.high))
                         for p in space.parameters])
    return to_unit(space, np.array(rows, float).reshape(-1, len(space.names)), "refine")


def merge(points: np.ndarray, taken: np.ndarray, tol: float = DUPLICATE_UNIT) -> np.ndarray:
    """``points`` without those within ``tol`` (max norm) of ``taken`` or of an earlier one."""
    return pick(points, np.zeros(len(points)), taken, len(points), tol)


def candidates(centres: np.ndarray, axes: list[int], seed: int, n: int = CANDIDATES,
               radius: float = RADIUS_UNIT) -> np.ndarray:
    """``n`` points per centre (Sobol, scrambled by ``seed``) in the box of half-width
    ``radius`` around it along ``axes`` (the other coordinates held), clipped to the cube."""
    s = qmc.Sobol(len(axes), scramble=True, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # n need not be a power of 2
        offsets = (2.0 * s.random(n) - 1.0) * radius
    out = []
    for c in centres:
        X = np.repeat(c[None, :], n, axis=0)
        X[:, axes] += offsets
        out.append(np.clip(X, 0.0, 1.0))
    return np.vstack(out) if out else np.zeros((0, centres.shape[1]))


# -- the committee -----------------------------------------------------------------------------
def committee(store, members: int = COMMITTEE, seed: int = 0) -> list:
    """Up to ``members`` BearingLaws, member k fitted on the store's ok runs without the k-th
    of ``members`` random folds; a member that too few runs leave unfittable is left out."""
    from tpjb.surrogates.laws.bearing import BearingLaws

    arr = store.to_arrays()
    n = len(arr["index"])
    folds = np.array_split(np.random.default_rng(seed).permutation(n), members)
    out = []
    for fold in folds:
        keep = np.setdiff1d(np.arange(n), fold)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # lowered degrees: said by the main fit's history
            try:
                out.append(BearingLaws().fit(_Rows(store, arr, keep)))
            except ConfigError:  # too few runs (or pressurised ones) without this fold
                continue
    return out


def spread(members: list, X: np.ndarray, tolerances: dict, margin: float) -> np.ndarray:
    """Per point of X (physical, the space's order): the committee's largest standard
    deviation in units of what verification tolerates: the supply flow relative to its mean
    over ``tolerances["flow"]``, each K and C entry relative to its matrix's larger direct term
    over ``tolerances["coefficients"]``, each sump's pressure fraction over the margin (at
    least 1 % of the supply pressure). Zero everywhere with fewer than two members: the
    candidates are then taken in their (space-filling) order."""
    from .verify import COEFFICIENTS

    if len(members) < 2:
        return np.zeros(len(X))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # outside the box or drained: predicted all the same
        preds = [m.predict(X, [k for k in m.outputs_ if k == "supply_flow_m3_s"
                               or k.endswith("_fraction") or k in COEFFICIENTS]) for m in members]
    keys = set.intersection(*(set(p) for p in preds))
    score = np.zeros(len(X))
    if "supply_flow_m3_s" in keys:
        q = np.array([p["supply_flow_m3_s"] for p in preds])
        score = np.maximum(score, q.std(axis=0) / np.abs(q.mean(axis=0)) / tolerances["flow"])
    for m in "KC":
        names = [k for k in COEFFICIENTS if k.startswith(m) and k in keys]
        direct = [k for k in names if k[1] == k[2]]
        if not direct:
            continue
        ref = np.max([np.abs(np.mean([p[k] for p in preds], axis=0)) for k in direct], axis=0)
        for k in names:
            v = np.array([p[k] for p in preds])
            score = np.maximum(score, v.std(axis=0) / ref / tolerances["coefficients"])
    for k in sorted(x for x in keys if x.endswith("_fraction")):
        v = np.array([p[k] for p in preds])
        score = np.maximum(score, v.std(axis=0) / max(margin, 0.01))
    return score


def pick(cands: np.ndarray, score: np.ndarray, taken: np.ndarray, n: int,
         spacing: float = SPACING_UNIT) -> np.ndarray:
    """Up to ``n`` candidates by decreasing score, each at least ``spacing`` (max norm) from
    ``taken`` and from those picked before it."""
    chosen = []
    for i in np.argsort(-score, kind="stable"):
        if len(chosen) == n:
            break
        others = chosen + list(taken)
        if not others or np.min(np.max(np.abs(np.asarray(others) - cands[i]), axis=1)) >= spacing:
            chosen.append(cands[i])
    return np.array(chosen, float).reshape(-1, cands.shape[1])


class _Rows(Store):
    """A store seen through ``rows`` of its ok runs, for ``BearingLaws.fit`` (which reads a
    store's arrays, design and headers): nothing is read or written again."""

    def __init__(self, store, arr, rows):
        super().__init__(store.path)
        self._design = store.design()
        self._arr = {"names": arr["names"], "index": arr["index"][rows],
                     "inputs": arr["inputs"][rows],
                     "outputs": {k: v[rows] for k, v in arr["outputs"].items()}, "fields": {}}

    def to_arrays(self):
        return self._arr

    def design(self):
        return self._design

    def headers(self):
        return {}


# -- the loop ----------------------------------------------------------------------------------
def summary(verification: dict) -> dict:
    """Worst flow error, worst K/C error (fractions) and the lowest full-model sump fraction
    of a verification (None where no point gives it)."""
    from .verify import COEFFICIENTS

    flow, coef, sump = [], [], []
    for bearings in verification["cases"].values():
        for e in bearings.values():
            err = e["errors"]
            if "supply_flow_m3_s" in err:
                flow.append(abs(err["supply_flow_m3_s"]))
            coef += [abs(err[k]) for k in COEFFICIENTS if k in err]
            sump += e["full_model"].get("sump_fractions", [])
    return {"worst_flow_error": max(flow, default=None), "worst_coefficient_error":
            max(coef, default=None), "min_sump_fraction": min(sump, default=None)}


def format_iteration(h: dict) -> str:
    """One iteration as one line."""
    return f"refine {h['iteration']}: {h['runs']} runs (+{h['added']}), {format_outcome(h)}"


def format_outcome(h: dict) -> str:
    """What a fit gave (a record of ``fit_and_verify``): objective, errors, agreement."""
    def pct(v):
        return "-" if v is None else f"{100 * v:.2f} %"

    if h["objective"] is None:
        return f"no optimum ({h['failures'][0]})"
    return (f"objective {h['objective']:.4f} {h['objective_unit']}, worst flow error "
            f"{pct(h['worst_flow_error'])}, worst K/C error {pct(h['worst_coefficient_error'])}, "
            f"min full-model sump {pct(h['min_sump_fraction'])} of supply: "
            + ("confirmed" if h["passed"] else f"not confirmed ({len(h['failures'])} failures)"))


def default_laws_path(store_path) -> Path:
    """``STORE.laws.json`` beside the store folder (inside it, it would look like a record)."""
    p = Path(store_path)
    return p.with_name(p.name + ".laws.json")


def refine(network, space, store, *, root=None, start: int = 32, budget: int = 128,
           per_iteration: int = 8, laws_out=None, workers: int | None = None,
           scheduler: str | None = None, report=None, progress: bool = True) -> Refinement:
    """Refine the laws of ``network`` (a TOML file, or its mapping with paths relative to
    ``root``) on ``store`` (a ``Store`` over ``space``) until the full model confirms the
    optimum or the store holds ``budget`` runs. An empty store starts with a Sobol design of
    ``start`` runs (seed 0). ``report(line)`` is told of each iteration. A batch stopped early
    (a worker died, Ctrl-C), or a scheduler that no longer answers for the next batch, ends
    the refinement with ``stopped`` and ``early`` saying so; a ConfigError (bad input, an
    unreachable scheduler at the start, store in use) is raised."""
    from tpjb.errors import SchedulerUnreachable
    from tpjb.training.design import append, make_design
    from tpjb.training.runner import lost_scheduler, pending, run

    for name, v in (("start", start), ("budget", budget), ("per_iteration", per_iteration)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ConfigError(f"refine: {name} must be an integer >= 1, got {v!r}")
    tgt = target(network, space, root)
    laws_path = Path(laws_out) if laws_out is not None else default_laws_path(store.path)
    report = report or (lambda line: None)
    t0 = time.perf_counter()

    def batch(design, first=False):
        """(runs computed, why it stopped early or "", stopped early). A scheduler that does
        not answer for a later batch was lost between batches (killed during a fit, say): a
        stop as one lost during a batch is; for the first it is bad input."""
        try:
            s = run(design, store, workers=workers, scheduler=scheduler, progress=progress)
        except SchedulerUnreachable:
            if first:
                raise
            done = len(design) - len(pending(design, store))
            return 0, lost_scheduler(scheduler, done, len(design)), True
        return s["computed"], s["stopped"], bool(s["stopped"])

    if (store.path / "design.json").exists():
        design = store.design()
        if design.space.hash() != space.hash():
            raise ConfigError(f"refine: the store {store.path} was run over another space than "
                              "--space (give that space, or a new store)")
    else:
        if start > budget:
            raise ConfigError(f"refine: start ({start}) must be <= budget ({budget})")
        design = make_design(space, start, "sobol", seed=0)
    # a new store's start, or what a crash left pending
    added, stopped, early = batch(design, first=True)
    history, verification, passed = [], None, False
    while not stopped:
        fit, verification, net = fit_and_verify(store, tgt, laws_path)
        h = {"iteration": len(history) + 1, "runs": len(design), "added": added, **fit,
             "new_points": []}
        history.append(h)
        report(format_iteration(h))
        if h["passed"]:
            passed = True
            break
        room = budget - len(design)
        if room <= 0:
            stopped = (f"the budget of {budget} full-model runs is spent ({len(design)} in the "
                       "store)")
            break
        new = _new_points(store, design, net, space, tgt.names, verification,
                          min(room, per_iteration))
        if not len(new):
            stopped = "no new point to add (every candidate is already in the store)"
            break
        design = append(design, new)
        h["new_points"] = [dict(zip(space.names, map(float, x))) for x in new]
        added, stopped, early = batch(design)
    return Refinement(passed, history, verification, str(laws_path), len(design),
                      sum(h["verification_runs"] for h in history), time.perf_counter() - t0,
                      stopped, early, history[-1]["optimum"] if history else {})


def _new_points(store, design, net, space, names, verification, n):
    """Up to ``n`` new points (physical, the space's order): the verified operating points,
    then the committee's most uncertain candidates around them (see the module docstring)."""
    from .verify import TOLERANCES

    if verification is not None:
        centres = verified_points(verification, space, names)
        tol, margin = verification["tolerances"], verification["min_sump_pressure_fraction"]
    else:
        centres = start_points(net, space, names)
        tol, margin = TOLERANCES, 0.0
    chosen = merge(centres, design.unit)[:n] if verification is not None else centres[:0]
    if len(chosen) < n:
        # seeded by the store's size: reproducible, and new candidates on every iteration
        cands = candidates(centres, solved_axes(net, space, names), seed=len(design))
        members = committee(store, seed=len(design))
        score = spread(members, _physical(space, cands), tol, margin)
        chosen = np.vstack([chosen, pick(cands, score, np.vstack([design.unit, chosen]),
                                         n - len(chosen))])
    return _physical(space, chosen)


def _physical(space, unit: np.ndarray) -> np.ndarray:
    """Physical values of unit-cube points (the inverse of ``design.to_unit``; integer
    parameters rounded to their levels), kept in the box against rounding at its faces."""
    if not len(unit):
        return np.zeros((0, len(space.parameters)))
    return np.column_stack([np.clip(p.from_unit(unit[:, k]), p.low, p.high)
                            for k, p in enumerate(space.parameters)])
