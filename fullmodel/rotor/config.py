"""Rotor-bearing systems from TOML: shaft stations, disks, unbalances, bearings.

::

    [material]                 # shaft steel (defaults: 2.1e11 Pa, 0.3, 7850 kg/m3)
    E_Pa = 2.1e11
    [damping]                  # Rayleigh material damping C = alpha M + beta K (default 0)
    beta_s = 2e-5
    [[shaft]]                  # stations from z = 0, in order
    length_m = 0.5
    outer_diameter_m = 0.17
    n_elements = 5             # default 1
    [[disk]]                   # at a station boundary (node) z_m
    z_m = 0.049
    mass_kg = 20.0
    [[unbalance]]
    z_m = 0.049
    mass_eccentricity_kg_m = 2.6e-4
    phase_deg = 0.0
    [[bearing]]                # a bearing case file (its load is replaced by the static
    z_m = 0.35                 # reaction of the rotor's weight), or constant k_N_m / c_N_s_m
    case = "test_rig_5pad_lop.toml"
    [analysis]
    speeds_rpm = [1000.0, 22000.0]
    n_speeds = 41
    response_z_m = [0.049]     # nodes reported in the unbalance response
    af_tolerance = 0.02        # unbalance peaks refined until their AF changes less than this
    max_added_speeds = 200     # speeds the refinement may add (each: a bearing solve; 0: none)
    operating_rpm = [7500.0, 8500.0]  # [min, max continuous]: API 617 separation margins
    runup_rpm = [2000.0, 9000.0]   # nonlinear run-up at constant acceleration
    runup_time_s = 10.0
    [morton]                   # Morton-effect loop (``morton``): the bearing whose journal
    z_m = 0.35                 # heats, solved with a thermal model (its case's own, or
    physics = "thd"            # this override, with the supply temperature it then needs)
    supply_temperature_C = 40.0
    speeds_rpm = [2000.0, 22000.0] # threshold sweep (default analysis.speeds_rpm, n_speeds)

Positions are in metres from the left end; a disk, unbalance or bearing must sit on a node
(a station boundary or an element boundary), within 1 um.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError
from tpjb.fullmodel.config import make_case
from tpjb.schema import check_integer, check_number, read_toml
from .fe_rotor import Disk, Material, Rotor, ShaftElement, Unbalance
from .hot_spot import JournalSolid
from .morton import MortonBearing
from .rotordynamics import (
    LinearBearing, UnbalanceSweep, campbell, constant_bearing, full_model_bearing,
    resolve_unbalance, system,
)

SECTIONS = ("material", "damping", "shaft", "disk", "unbalance", "bearing", "analysis",
            "morton")


@dataclass
class RotorSystem:
    rotor: Rotor
    bearings: list[LinearBearing]
    bearing_cases: list[dict | None]  # config mappings of full-model bearings
    speeds_rad_s: np.ndarray
    response_nodes: list[int]
    reactions_N: np.ndarray  # static weight share carried by each bearing [N]
    runup_rpm: tuple[float, float] = (1000.0, 10000.0)
    runup_time_s: float = 10.0
    runup_max_time_s: float = 3600.0  # wall-time and step budgets of the run-up
    runup_max_steps: int = 1_000_000
    morton: MortonBearing | None = None  # the [morton] section, if any
    af_tolerance: float = 0.02  # the unbalance peaks' refinement (``resolve_unbalance``)
    max_added_speeds: int = 200
    operating_rad_s: tuple[float, float] | None = None  # [min, max continuous] speed

    def unbalance(self, critical_speeds=None, n_modes: int = 8) -> UnbalanceSweep:
        """The unbalance response at the response nodes, its peaks resolved: the damped
        critical speeds (default: the Campbell diagram's on the speed grid) seed the
        refinement."""
        crit = critical_speeds
        if not self.max_added_speeds:
            crit = []
        elif crit is None:
            crit = campbell(self.rotor, self.bearings, self.speeds_rad_s, n_modes).critical_speeds()
        return resolve_unbalance(self.rotor, self.bearings, self.speeds_rad_s,
                                 self.response_nodes, crit, self.af_tolerance,
                                 self.max_added_speeds, self.operating_rad_s)


def _num(t, key, sec, lo=-math.inf, hi=math.inf, lo_ok=False, default=None):
    v = t.get(key, default)
    if v is None:
        raise ConfigError(f"{sec}.{key}: required")
    return check_number(v, f"{sec}.{key}", lo, hi, lo_ok)


def load_rotor(path) -> RotorSystem:
    path = Path(path)
    data = read_toml(path, "rotor config")
    return make_rotor(data, path.parent)


def make_rotor(data: dict, root: Path = Path(".")) -> RotorSystem:
    for sec in data:
        if sec not in SECTIONS:
            raise ConfigError(f"rotor config: unknown section [{sec}] (admissible: {', '.join(SECTIONS)})")
    m = data.get("material", {})
    mat = Material(_num(m, "E_Pa", "material", 0.0, default=2.1e11),
                   _num(m, "poisson", "material", 0.0, 0.5, default=0.3),
                   _num(m, "density_kg_m3", "material", 0.0, default=7850.0))
    if not data.get("shaft"):
        raise ConfigError("rotor config: needs at least one [[shaft]] station")
    elements = []
    for k, s in enumerate(data["shaft"]):
        sec = f"shaft[{k}]"
        L = _num(s, "length_m", sec, 0.0, 100.0)
        do = _num(s, "outer_diameter_m", sec, 0.0, 10.0)
        di = _num(s, "inner_diameter_m", sec, 0.0, do, lo_ok=True, default=0.0)
        n = s.get("n_elements", 1)
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 1000:
            raise ConfigError(f"{sec}.n_elements: must be an integer in [1, 1000], got {n!r}")
        elements += [ShaftElement(L / n, do, di, mat)] * n
    z = np.r_[0.0, np.cumsum([e.length_m for e in elements])]

    def node(t, sec):
        zz = _num(t, "z_m", sec, -1e-9, z[-1] + 1e-9)
        k = int(np.argmin(np.abs(z - zz)))
        if abs(z[k] - zz) > 1e-6:
            raise ConfigError(f"{sec}.z_m: {zz:g} m is not on a node (nearest {z[k]:g} m); "
                              "split a shaft station there")
        return k

    disks = [Disk(node(d, f"disk[{k}]"), _num(d, "mass_kg", f"disk[{k}]", 0.0, lo_ok=True),
                  _num(d, "polar_inertia_kg_m2", f"disk[{k}]", 0.0, lo_ok=True, default=0.0),
                  _num(d, "transverse_inertia_kg_m2", f"disk[{k}]", 0.0, lo_ok=True, default=0.0))
             for k, d in enumerate(data.get("disk", []))]
    unb = [Unbalance(node(u, f"unbalance[{k}]"),
                     _num(u, "mass_eccentricity_kg_m", f"unbalance[{k}]", 0.0, lo_ok=True),
                     math.radians(_num(u, "phase_deg", f"unbalance[{k}]", default=0.0)))
           for k, u in enumerate(data.get("unbalance", []))]
    dmp = data.get("damping", {})
    rotor = Rotor(elements, disks, unb, (_num(dmp, "alpha_1_s", "damping", 0.0, lo_ok=True, default=0.0),
                                         _num(dmp, "beta_s", "damping", 0.0, lo_ok=True, default=0.0)))
    if not data.get("bearing"):
        raise ConfigError("rotor config: needs at least one [[bearing]]")
    nodes = [node(b, f"bearing[{k}]") for k, b in enumerate(data["bearing"])]
    reactions = static_reactions(rotor, nodes)
    bearings, cases = [], []
    for k, (b, n) in enumerate(zip(data["bearing"], nodes)):
        sec = f"bearing[{k}]"
        if "case" in b:
            bc = read_toml(root / b["case"], f"{sec}.case")
            bc.setdefault("operating", {})["load_N"] = [0.0, -float(reactions[k])]
            make_case(bc)  # validate now, not inside the speed sweep
            bearings.append(full_model_bearing(n, _case_at_speed(bc)))
            cases.append(bc)
        else:
            bearings.append(constant_bearing(n, _num(b, "k_N_m", sec, 0.0),
                                             _num(b, "c_N_s_m", sec, 0.0, lo_ok=True, default=0.0)))
            cases.append(None)
    a = data.get("analysis", {})
    sp = a.get("speeds_rpm", [100.0, 10000.0])
    if not (isinstance(sp, list) and len(sp) == 2 and 0 < sp[0] < sp[1]):
        raise ConfigError(f"analysis.speeds_rpm: must be [min, max] with 0 < min < max, got {sp!r}")
    ns = check_integer(a.get("n_speeds", 41), "analysis.n_speeds", 2, 10000)
    speeds = np.linspace(sp[0], sp[1], ns) * math.pi / 30
    resp = [node({"z_m": zz}, "analysis.response_z_m") for zz in a.get("response_z_m", [])]
    ru = a.get("runup_rpm", [sp[0], sp[1]])
    if not (isinstance(ru, list) and len(ru) == 2 and 0 < ru[0] and 0 < ru[1]):
        raise ConfigError(f"analysis.runup_rpm: must be [start, end] > 0, got {ru!r}")
    op = a.get("operating_rpm")
    if op is not None and not (isinstance(op, list) and len(op) == 2
                               and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                       for v in op) and 0 < op[0] <= op[1]):
        raise ConfigError(f"analysis.operating_rpm: must be [min, max] with 0 < min <= max, "
                          f"got {op!r}")
    refine = (_num(a, "af_tolerance", "analysis", 1e-4, 0.5, lo_ok=True, default=0.02),
              check_integer(a.get("max_added_speeds", 200), "analysis.max_added_speeds", 0,
                            10000),
              None if op is None else (op[0] * math.pi / 30, op[1] * math.pi / 30))
    morton = (None if "morton" not in data
              else _morton(data["morton"], nodes, cases, mat, sp, ns, node))
    return RotorSystem(rotor, bearings, cases, speeds, resp or sorted(set(nodes)), reactions,
                       (float(ru[0]), float(ru[1])),
                       _num(a, "runup_time_s", "analysis", 0.0, 1e4, default=10.0),
                       _num(a, "runup_max_time_s", "analysis", 0.0, 1e7, default=3600.0),
                       check_integer(a.get("runup_max_steps", 1_000_000),
                                     "analysis.runup_max_steps", 1, 10**9), morton, *refine)


MORTON_KEYS = ("z_m", "physics", "supply_temperature_C", "journal_conductivity_W_mK",
               "journal_expansion_1_K", "journal_density_kg_m3", "journal_specific_heat_J_kgK",
               "speeds_rpm", "n_speeds", "n_phases", "probe_orbit_m",
               "tolerance", "max_iterations")


def _morton(m: dict, nodes, cases, mat: Material, sp, ns, node) -> MortonBearing:
    """The ``[morton]`` section: the bearing at ``z_m`` with its case's thermal model."""
    for k in m:
        if k not in MORTON_KEYS:
            raise ConfigError(f"morton.{k}: unknown key (admissible: {', '.join(MORTON_KEYS)})")
    n = node(m, "morton")
    if n not in nodes:
        raise ConfigError(f"morton.z_m: no [[bearing]] at {m['z_m']:g} m")
    k = nodes.index(n)
    if cases[k] is None:
        raise ConfigError(f"morton.z_m: bearing[{k}] is a constant k, c bearing; the hot spot "
                          "needs a bearing case")
    bc = copy.deepcopy(cases[k])
    physics = m.get("physics", bc.get("model", {}).get("physics", "isothermal"))
    if physics not in ("thd", "tehd"):
        raise ConfigError(f"morton.physics: must be 'thd' or 'tehd' (the bearing case's is "
                          f"{physics!r}), got {physics!r}")
    bc.setdefault("model", {})["physics"] = physics
    op = bc["operating"]
    if "supply_temperature_C" in m:
        op["supply_temperature_C"] = _num(m, "supply_temperature_C", "morton", -50.0, 300.0)
        op.pop("temperature_C", None)
    elif "supply_temperature_C" not in op:
        raise ConfigError("morton.supply_temperature_C: required, the bearing case gives no "
                          "operating.supply_temperature_C")
    make_case(bc)  # validate now, not inside the speed sweep
    spm = m.get("speeds_rpm", sp)
    if not (isinstance(spm, list) and len(spm) == 2 and 0 < spm[0] < spm[1]):
        raise ConfigError(f"morton.speeds_rpm: must be [min, max] with 0 < min < max, got {spm!r}")
    nsm = check_integer(m.get("n_speeds", ns), "morton.n_speeds", 2, 10000)
    d = JournalSolid()
    solid = JournalSolid(_num(m, "journal_conductivity_W_mK", "morton", 0.0, 1e4,
                              default=d.conductivity_W_mK),
                         _num(m, "journal_expansion_1_K", "morton", 0.0, 1e-3, lo_ok=True,
                              default=d.expansion_1_K), mat.E_Pa,
                         _num(m, "journal_density_kg_m3", "morton", 10.0, 1e5, lo_ok=True,
                              default=d.density_kg_m3),
                         _num(m, "journal_specific_heat_J_kgK", "morton", 10.0, 1e5, lo_ok=True,
                              default=d.specific_heat_J_kgK))
    return MortonBearing(k, bc, solid, np.linspace(spm[0], spm[1], nsm) * math.pi / 30,
                         check_integer(m.get("n_phases", 16), "morton.n_phases", 8, 720),
                         _num(m, "probe_orbit_m", "morton", 0.0, 1e-4, default=1e-7),
                         _num(m, "tolerance", "morton", 0.0, 0.1, default=1e-6),
                         check_integer(m.get("max_iterations", 200), "morton.max_iterations",
                                       1, 100000))


def _case_at_speed(bc: dict):
    def case(omega):
        d = copy.deepcopy(bc)
        d["operating"]["speed_rpm"] = omega * 30 / math.pi
        return make_case(d)
    return case


def static_reactions(rotor: Rotor, nodes: list[int]) -> np.ndarray:
    """Weight [N] carried by each bearing node: the rotor's gravity load on stiff vertical
    supports there (exact for two bearings; the shaft's own flexibility for more)."""
    kref = 1e6 * np.abs(np.diag(rotor.K)).max()
    stiff = [constant_bearing(n, kref) for n in nodes]
    _, _, K = system(rotor, stiff, 0.0)
    q = np.linalg.solve(K, rotor.gravity())
    return np.array([kref * -q[4 * n + 1] for n in nodes])
