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
from tpjb.schema import (
    Int, List, Num, Obj, Pair, Str, in_file, param, read_toml, table_of, unknown_key,
)
from .fe_rotor import Disk, Material, Rotor, ShaftElement, Unbalance
from .hot_spot import JournalSolid
from .morton import MortonBearing
from .rotordynamics import (
    LinearBearing, UnbalanceSweep, campbell, constant_bearing, full_model_bearing,
    resolve_unbalance, system,
)

MAX_RPM = 1e6  # speeds: below a million rpm (the fastest turbomachines run at about 1e5)
SPEED = Num(gt=0.0, le=MAX_RPM)


@dataclass
class RotorSystem:
    rotor: Rotor
    bearings: list[LinearBearing]
    bearing_cases: list[dict | None]  # config mappings of full-model bearings
    speeds_rad_s: np.ndarray
    response_nodes: list[int]
    reactions_N: np.ndarray  # static weight share carried by each bearing [N]
    runup_rpm: tuple[float, float] = (1000.0, 10000.0)
    runup_time_s: float = param(10.0, Num(gt=0.0, lt=1e4), "nonlinear run-up duration [s]")
    runup_max_time_s: float = param(3600.0, Num(gt=0.0, lt=1e7), "wall-time budget of the "
                                    "run-up [s]")  # and its step budget:
    runup_max_steps: int = param(1_000_000, Int(ge=1, le=10**9), "step budget of the run-up")
    morton: MortonBearing | None = None  # the [morton] section, if any
    # the unbalance peaks' refinement (``resolve_unbalance``)
    af_tolerance: float = param(0.02, Num(ge=1e-4, lt=0.5), "the unbalance peaks are refined "
                                "until their amplification factor changes less than this")
    max_added_speeds: int = param(200, Int(ge=0, le=10000), "speeds the refinement may add "
                                  "(each one bearing solve per full-model bearing)")
    operating_rad_s: tuple[float, float] | None = None  # [min, max continuous] speed
    max_time_s: float = param(3600.0, Num(gt=0.0, lt=1e7), "wall-time budget of the Campbell "
                              "and unbalance sweeps together [s]")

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


# -- the rotor file's tables: ranges physically sensible, stated in docs/config.md -------------
Z = Num(ge=-1e-9, le=1e3)  # a position on the shaft [m]; checked against its nodes after
MATERIAL = table_of(Material)
DAMPING = Obj({"alpha_1_s": Num(ge=0.0, le=1e4), "beta_s": Num(ge=0.0, le=0.1)},
              defaults={"alpha_1_s": 0.0, "beta_s": 0.0},
              docs={"alpha_1_s": "Rayleigh damping C = alpha M + beta K: alpha [1/s]",
                    "beta_s": "beta [s] (a modal damping ratio beta w / 2)"})
SHAFT = Obj({"length_m": Num(gt=0.0, lt=100.0), "outer_diameter_m": Num(gt=0.0, lt=10.0),
             "inner_diameter_m": Num(ge=0.0, lt=10.0), "n_elements": Int(ge=1, le=1000)},
            defaults={"inner_diameter_m": 0.0, "n_elements": 1},
            docs={"length_m": "station length, the stations in order from z = 0",
                  "inner_diameter_m": "bore, below outer_diameter_m",
                  "n_elements": "beam elements of the station"})
DISK = Obj({"z_m": Z, "mass_kg": Num(ge=0.0, le=1e6), "polar_inertia_kg_m2": Num(ge=0.0, le=1e7),
            "transverse_inertia_kg_m2": Num(ge=0.0, le=1e7)},
           defaults={"polar_inertia_kg_m2": 0.0, "transverse_inertia_kg_m2": 0.0},
           docs={"z_m": "a node's position [m]", "mass_kg": "rigid disk on the node"})
UNBALANCE = Obj({"z_m": Z, "mass_eccentricity_kg_m": Num(ge=0.0, le=10.0),
                 "phase_deg": Num(ge=-360.0, le=360.0)}, defaults={"phase_deg": 0.0})
BEARING = Obj({"z_m": Z, "case": Str(), "k_N_m": Num(gt=0.0, le=1e12),
               "c_N_s_m": Num(ge=0.0, le=1e9)},
              optional=("case", "k_N_m", "c_N_s_m"),
              docs={"z_m": "a node's position [m]; at least two bearings, on distinct nodes",
                    "case": "a bearing case file (relative to the rotor file); its load is "
                            "replaced by the static reaction of the rotor's weight",
                    "k_N_m": "or a constant isotropic bearing: stiffness",
                    "c_N_s_m": "and damping (default 0)"})
ANALYSIS = table_of(RotorSystem, extra={
    "speeds_rpm": Pair(item=SPEED), "n_speeds": Int(ge=2, le=10000),
    "response_z_m": List(Z), "operating_rpm": Pair(strict=False, item=SPEED),
    "runup_rpm": List(SPEED, 2, max_len=2)},
    defaults={"speeds_rpm": [100.0, 10000.0], "n_speeds": 41},
    optional=("response_z_m", "operating_rpm", "runup_rpm"))
ANALYSIS.docs.update(speeds_rpm="speed range [min, max] [rpm]", n_speeds="speeds of the grid",
                     response_z_m="nodes reported in the unbalance response (default: the "
                                  "bearing nodes)",
                     operating_rpm="operating range [min, max continuous] for the actual API "
                                   "617 separation margins",
                     runup_rpm="nonlinear run-up [start, end] at constant acceleration "
                               "(default: speeds_rpm)")
MORTON = table_of((JournalSolid, MortonBearing), extra={
    "z_m": Z, "physics": Str(("thd", "tehd")),
    "supply_temperature_C": Num(gt=-50.0, lt=300.0), "speeds_rpm": Pair(item=SPEED),
    "n_speeds": Int(ge=2, le=10000)},
    optional=("physics", "supply_temperature_C", "speeds_rpm", "n_speeds"))
MORTON.docs.update(z_m="the heating bearing's position [m]", physics="its thermal model "
                   "(default: its case's)", supply_temperature_C="its supply temperature "
                   "(needed where its case is isothermal)", speeds_rpm="threshold sweep "
                   "(default: [analysis])", n_speeds="(default: [analysis])")
ROTOR_FILE = Obj({"material": MATERIAL, "damping": DAMPING, "shaft": List(SHAFT, 1),
                  "disk": List(DISK), "unbalance": List(UNBALANCE), "bearing": List(BEARING, 1),
                  "analysis": ANALYSIS, "morton": MORTON},
                 optional=("morton",),
                 defaults={"material": MATERIAL.read({}, ""), "damping": DAMPING.read({}, ""),
                           "disk": [], "unbalance": [], "analysis": ANALYSIS.read({}, "")})
TABLES = [("[material]", MATERIAL), ("[damping]", DAMPING), ("[[shaft]]", SHAFT),
          ("[[disk]]", DISK), ("[[unbalance]]", UNBALANCE), ("[[bearing]]", BEARING),
          ("[analysis]", ANALYSIS), ("[morton]", MORTON)]


def load_rotor(path) -> RotorSystem:
    path = Path(path)
    data = read_toml(path, "rotor config")
    with in_file(path):
        return make_rotor(data, path.parent)


def make_rotor(data: dict, root: Path = Path(".")) -> RotorSystem:
    """Validate a rotor mapping (as parsed from TOML) into a ``RotorSystem``: every table
    checked against the specs above, then the relations between them (positions on nodes, two
    bearing supports at least)."""
    for sec in data:
        if sec not in ROTOR_FILE.fields:
            unknown_key("", sec, ROTOR_FILE.fields, "section")
    d = ROTOR_FILE(data, "")
    mat = MATERIAL.build(Material, d["material"])
    elements = []
    for k, s in enumerate(d["shaft"]):
        if s["inner_diameter_m"] >= s["outer_diameter_m"]:
            raise ConfigError(f"shaft[{k}].inner_diameter_m: must be < outer_diameter_m = "
                              f"{s['outer_diameter_m']:g}, got {s['inner_diameter_m']:g}")
        n = s["n_elements"]
        elements += [ShaftElement(s["length_m"] / n, s["outer_diameter_m"],
                                  s["inner_diameter_m"], mat)] * n
    z = np.r_[0.0, np.cumsum([e.length_m for e in elements])]

    def node(zz, where):
        k = int(np.argmin(np.abs(z - zz)))
        if abs(z[k] - zz) > 1e-6:
            raise ConfigError(f"{where}: {zz:g} m is not on a node (nearest {z[k]:g} m); "
                              "split a shaft station there")
        return k

    disks = [Disk(node(t["z_m"], f"disk[{k}].z_m"), t["mass_kg"], t["polar_inertia_kg_m2"],
                  t["transverse_inertia_kg_m2"]) for k, t in enumerate(d["disk"])]
    unb = [Unbalance(node(u["z_m"], f"unbalance[{k}].z_m"), u["mass_eccentricity_kg_m"],
                     math.radians(u["phase_deg"])) for k, u in enumerate(d["unbalance"])]
    rotor = Rotor(elements, disks, unb, (d["damping"]["alpha_1_s"], d["damping"]["beta_s"]))
    nodes = _supports(d["bearing"], node)
    reactions = static_reactions(rotor, nodes)
    bearings, cases = [], []
    for k, (b, n) in enumerate(zip(d["bearing"], nodes)):
        if "case" in b:
            path = root / b["case"]
            bc = read_toml(path, f"bearing[{k}].case")
            bc.setdefault("operating", {})["load_N"] = [0.0, -float(reactions[k])]
            with in_file(path):
                make_case(bc)  # validate now, not inside the speed sweep
            bearings.append(full_model_bearing(n, _case_at_speed(bc)))
            cases.append(bc)
        else:
            bearings.append(constant_bearing(n, b["k_N_m"], b.get("c_N_s_m", 0.0)))
            cases.append(None)
    a = d["analysis"]
    sp, ns = a["speeds_rpm"], a["n_speeds"]
    speeds = np.linspace(sp[0], sp[1], ns) * math.pi / 30
    resp = [node(zz, f"analysis.response_z_m[{i}]") for i, zz in enumerate(a.get("response_z_m", []))]
    ru = a.get("runup_rpm", sp)
    op = a.get("operating_rpm")
    morton = (None if "morton" not in d
              else _morton(d["morton"], nodes, cases, mat, sp, ns, node))
    return RotorSystem(rotor, bearings, cases, speeds, resp or sorted(set(nodes)), reactions,
                       (float(ru[0]), float(ru[1])), a["runup_time_s"], a["runup_max_time_s"],
                       a["runup_max_steps"], morton, a["af_tolerance"], a["max_added_speeds"],
                       None if op is None else (op[0] * math.pi / 30, op[1] * math.pi / 30),
                       a["max_time_s"])


def _supports(bearings: list[dict], node) -> list[int]:
    """The bearings' nodes: a case file or a constant stiffness each, at least two supports on
    distinct nodes (the linear analysis has no support for a rigid-body mode otherwise)."""
    nodes = []
    for k, b in enumerate(bearings):
        if ("case" in b) == ("k_N_m" in b):
            raise ConfigError(f"bearing[{k}]: give case (a bearing case file) or k_N_m (a "
                              f"constant bearing), one of them, got "
                              f"{'both' if 'case' in b else 'neither'}")
        if "case" in b and "c_N_s_m" in b:
            raise ConfigError(f"bearing[{k}].c_N_s_m: only with k_N_m (a bearing case gives "
                              "its own damping)")
        n = node(b["z_m"], f"bearing[{k}].z_m")
        if n in nodes:
            raise ConfigError(f"bearing[{k}].z_m: on the node of bearing[{nodes.index(n)}] "
                              f"(z = {b['z_m']:g} m); two bearings on one node are one support")
        nodes.append(n)
    if len(nodes) < 2:
        raise ConfigError(f"bearing: the analysis needs at least two [[bearing]] supports "
                          f"(a rotor on one support has a rigid-body mode), got {len(nodes)}")
    return nodes


def _morton(m: dict, nodes, cases, mat: Material, sp, ns, node) -> MortonBearing:
    """The ``[morton]`` section: the bearing at ``z_m`` with its case's thermal model."""
    n = node(m["z_m"], "morton.z_m")
    if n not in nodes:
        raise ConfigError(f"morton.z_m: no [[bearing]] at {m['z_m']:g} m")
    k = nodes.index(n)
    if cases[k] is None:
        raise ConfigError(f"morton.z_m: bearing[{k}] is a constant k, c bearing; the hot spot "
                          "needs a bearing case")
    bc = copy.deepcopy(cases[k])
    physics = m.get("physics", bc.get("model", {}).get("physics", "isothermal"))
    if physics not in ("thd", "tehd"):  # the case's
        raise ConfigError(f"morton.physics: must be 'thd' or 'tehd' (the bearing case's is "
                          f"{physics!r}), got {physics!r}")
    bc.setdefault("model", {})["physics"] = physics
    op = bc["operating"]
    if "supply_temperature_C" in m:
        op["supply_temperature_C"] = m["supply_temperature_C"]
        op.pop("temperature_C", None)
    elif "supply_temperature_C" not in op:
        raise ConfigError("morton.supply_temperature_C: required, the bearing case gives no "
                          "operating.supply_temperature_C")
    make_case(bc)  # validate now, not inside the speed sweep
    spm, nsm = m.get("speeds_rpm", sp), m.get("n_speeds", ns)
    solid = JournalSolid(m["journal_conductivity_W_mK"], m["journal_expansion_1_K"], mat.E_Pa,
                         m["journal_density_kg_m3"], m["journal_specific_heat_J_kgK"])
    return MortonBearing(k, bc, solid, np.linspace(spm[0], spm[1], nsm) * math.pi / 30,
                         m["n_phases"], m["probe_orbit_m"], m["tolerance"], m["max_iterations"])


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
