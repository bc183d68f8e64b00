"""The laws file: its format, the outputs' dimensionless forms, and its schema in one place
(``LAWS_FILE``): every key with its type and admissible values, then the relations between
keys. Files are untrusted input; each spec checks a value and returns it converted (numbers
to float, number lists to arrays), and the first problem is one ConfigError line naming the
key path. Bounds are physical (SI) and generous; they exist so that a damaged number is
refused rather than turned into a finite but absurd prediction."""

from __future__ import annotations

import math

import numpy as np

from tpjb.schema import (
    Bool, Int, List, Map, Maybe, Num, Obj, Pair, Rule, Str, Vec, key_path, refuse,
)
from tpjb.training.space import PARAMETERS


FORMAT = "tpjb-laws-3"


# Outputs of a store and their dimensionless forms: name -> (scale kind, transform or None).
# Scale kinds: see BearingLaws._scale. None transform: log if every value is positive.
DIMENSIONLESS = {
    "eccentricity_ratio": ("one", "log"),
    "min_film_thickness_m": ("clearance", "log"),
    "power_loss_W": ("power", "log"),
    "oil_heat_W": ("power", "log"),   # the part of the power loss the oil carries away (TEHD)
    "max_pad_temperature_C": ("temperature", "log"),
    "outlet_temperature_C": ("temperature", "log"),
    **{f"K{a}{b}_N_m": ("stiffness", None) for a in "xy" for b in "xy"},
    **{f"C{a}{b}_N_s_m": ("damping", None) for a in "xy" for b in "xy"},
}
SYMBOLS = {"one": "{name}", "clearance": "{name} / Cb", "power": "{name} Cb / (mu w^2 R^3 L)",
           "temperature": "({name} - Ts) rho cp Cb^2 / (mu w R^2)", "stiffness": "{name} Cb / W",
           "damping": "{name} Cb w / W"}


COEF_MAX = 1e6    # fitted polynomial coefficients over [-1, 1]^d lie within about +-50
FILE_MAX_BYTES = 16 * 2**20  # the committed laws files are under 100 kB
FEATURES = ("ln_S", "ln_speed", "ln_Pi", "supply_temperature_C", "ln_clearance_ratio",
            "preload", "L_over_D", "pad_arc_deg", "pivot_offset", "n_pads")  # of _features
GEOMETRY_FEATURES = ("preload", "L_over_D", "pad_arc_deg", "pivot_offset")  # read from names


class Exponents:
    """A non-empty list of lists of integers in [0, ``hi``]: a table of monomial exponents."""

    def __init__(self, hi):
        self.hi = hi

    def __call__(self, v, where):
        if not isinstance(v, list) or not v or not all(isinstance(r, list) for r in v):
            refuse(where, "be a non-empty list of lists of exponents", v)
        for i, row in enumerate(v):
            if not all(type(x) is int and 0 <= x <= self.hi for x in row):
                refuse(key_path(where, f"[{i}]"), f"be integers in [0, {self.hi}]", row)
        return v


def _is_monomial_table(powers, n, degree) -> bool:
    """``powers`` == ``monomials(n, degree)``, checked without enumerating: as many distinct
    rows of n exponents of total <= degree as there are monomials, in that order."""
    if len(powers) != math.comb(n + degree, degree) or any(len(p) != n for p in powers):
        return False
    keys = [(sum(p), [-e for e in p]) for p in powers]
    return keys[-1][0] <= degree and all(a < b for a, b in zip(keys, keys[1:]))


def _group_law(transforms):
    return Obj({"degree": Int(ge=1, le=6), "transform": Str(transforms),
                "ridge": Num(ge=0, lt=1), "low": Vec(), "high": Vec(),
                "powers": Exponents(6),
                "coef": Vec(Num(ge=-COEF_MAX, le=COEF_MAX))},
               rules=[Rule("high", "have as many entries as low",
                           lambda g: len(g["high"]) == len(g["low"]),
                           lambda g: f"{len(g['high'])} for {len(g['low'])}"),
                      Rule("high", "be >= low in every entry",
                           lambda g: bool(np.all(g["low"] <= g["high"]))),
                      Rule("powers", "be the monomials of the degree in the features of low",
                           lambda g: _is_monomial_table(g["powers"], len(g["low"]), g["degree"])),
                      Rule("coef", "have one entry per monomial",
                           lambda g: len(g["coef"]) == len(g["powers"]),
                           lambda g: f"{len(g['coef'])} for {len(g['powers'])}")])


GROUP_LAW = _group_law(("log", "linear"))
FLOW_LAW = Obj({"degree": Int(ge=1, le=6), "e": Num(gt=0, le=100), "draw": _group_law(("log",)),
                "rms": Num(ge=0)},
               rules=[Rule("draw.degree", "be the flow law's degree",
                           lambda f: f["draw"]["degree"] == f["degree"])])
SUMP_LAW = Obj({"degree": Int(ge=1, le=6), "e": Num(gt=0, le=100),
                "draws": List(_group_law(("linear",)), 1)},
               rules=[Rule("draws", "each be of the sump laws' degree",
                           lambda s: all(g["degree"] == s["degree"] for g in s["draws"]))])
LUBRICANT = Obj({"name": Str(), "law": Str(("walther", "exponential", "constant")),
                 "density15_kg_m3": Num(ge=100, le=1e4), "expansion_1_K": Num(ge=0, lt=0.01),
                 "walther_A": Num(gt=0, le=100, nan_ok=True),
                 "walther_B": Num(gt=0, le=100, nan_ok=True),
                 "mu0_Pa_s": Num(gt=0, le=1e6, nan_ok=True), "beta_1_K": Num(ge=0, le=10),
                 "T0_C": Num(ge=-60, le=400)},
                rules=[Rule("walther_A", "be a number for the walther law",
                            lambda o: o["law"] != "walther"
                            or not math.isnan(o["walther_A"] + o["walther_B"])),
                       Rule("mu0_Pa_s", "be a number for an exponential or constant law",
                            lambda o: o["law"] == "walther" or not math.isnan(o["mu0_Pa_s"]))])
LONG_HOLES = ("orifice_Cd", "orifice_diameter_m", "orifice_length_m")
SUPPLY = Obj({"n_sumps": Int(ge=1, le=64), "orifice_CdA": Num(gt=0, le=1),
              "leakage_CdA": Num(ge=0, le=1), "density": Num(ge=100, le=1e4),
              "smoothing_Pa": Num(gt=0, le=1e6),
              "orifice_Cd_law": Str(("lichtarowicz",)), "orifice_Cd": Num(gt=0, le=1),
              "orifice_diameter_m": Num(gt=0, le=1), "orifice_length_m": Num(gt=0, le=10),
              "leakage_law": Str(("laminar",)), "leakage_conductance_m3": Num(ge=0, le=1e-3)},
             optional=("orifice_Cd_law", *LONG_HOLES, "leakage_law", "leakage_conductance_m3"),
             rules=[Rule("orifice_Cd_law", "come with orifice_Cd, orifice_diameter_m and "
                         "orifice_length_m (and they only with it)",
                         lambda s: all((k in s) == ("orifice_Cd_law" in s) for k in LONG_HOLES)),
                    Rule("leakage_law", "come with leakage_conductance_m3 (and it only with it)",
                         lambda s: ("leakage_law" in s) == ("leakage_conductance_m3" in s)),
                    Rule("leakage_CdA", "be > 0 for orifice leakage (no leakage_law)",
                         lambda s: "leakage_law" in s or s["leakage_CdA"] > 0)])
CONSTANTS = Obj({"R": Num(gt=0, le=10), "Cb": Num(gt=0, le=0.1), "L": Num(gt=0, le=10),
                 "n_pads": Int(ge=1, le=64), "speed_rpm": Num(gt=0, le=1e6),
                 "load_N": Num(gt=0, le=1e10), "supply_temperature_C": Num(ge=-60, le=400),
                 "thermal": Bool(), "lubricant": LUBRICANT, "supply": SUPPLY,
                 "supply_pressure_Pa": Num(ge=0, le=1e9)},
                optional=("supply", "supply_pressure_Pa"),
                rules=[Rule("supply_pressure_Pa", "be given with supply, and only then",
                            lambda c: ("supply" in c) == ("supply_pressure_Pa" in c))])
RANGE = Obj({"parameters": Map(Pair()), "features": Map(Pair(strict=False)),
             "surface_features": Map(Pair(strict=False))})
INFO = Map(lambda v, where: v)  # versions and revisions, kept as they are and never read
PROVENANCE = Obj({"store": Str(), "n_samples": Int(ge=1), "config_hash": Maybe(Str()),
                  "data_provenance": Maybe(INFO), "fitted_with": INFO,
                  "degree": Int(ge=1, le=6), "flow_degree": Int(ge=1, le=6)},
                 optional=("config_hash", "data_provenance", "fitted_with", "degree",
                           "flow_degree"))


# the calibrated case's supply-flow uncertainty (``calibration``, from its ``[calibration]``
# table; fullmodel.validation.uncertainty): the parameters the laws' sump balance takes, each
# with the constants.supply key that holds its value (None: leakage_Cd, held in leakage_CdA)
CALIBRATED = {"orifice_Cd": "orifice_Cd", "orifice_length_m": "orifice_length_m",
              "leakage_Cd": None, "leakage_conductance_m3": "leakage_conductance_m3"}
# which supply laws a calibrated parameter needs in constants.supply (True: the key present)
CALIBRATED_NEEDS = {"orifice_length_m": ("orifice_Cd_law", True),
                    "leakage_Cd": ("leakage_law", False),
                    "leakage_conductance_m3": ("leakage_law", True)}


def _psd(c) -> bool:
    C = np.array(c, float)
    return bool(np.allclose(C, C.T, rtol=1e-9, atol=0.0)
                and np.linalg.eigvalsh(C).min() >= -1e-12 * max(np.abs(C).max(), 1e-300))


CALIBRATION = Obj(
    {"parameters": List(Str(tuple(CALIBRATED)), 1, True), "values": Vec(Num(gt=0, le=10)),
     "covariance": List(Vec()), "discrepancy": Str(("normal", "mad", "huber")),
     "discrepancy_rel_std": Num(ge=0, lt=1)},
    rules=[Rule("values", "have one entry per parameter",
                lambda c: len(c["values"]) == len(c["parameters"])),
           Rule("covariance", "be a square matrix of the parameters' size",
                lambda c: len(c["covariance"]) == len(c["parameters"])
                and all(len(r) == len(c["parameters"]) for r in c["covariance"])),
           Rule("covariance", "be symmetric and positive semi-definite",
                lambda c: _psd(c["covariance"])),
           Rule("covariance", "give each parameter a standard error below its value",
                lambda c: bool(np.all(np.sqrt(np.diag(np.array(c["covariance"], float)))
                                      < c["values"])))])


def _calibration_off(d):
    """The first calibrated parameter the laws' supply does not take, or whose value is not the
    constants', or None."""
    sup = d["constants"].get("supply", {})
    for k, v in zip(d["calibration"]["parameters"], d["calibration"]["values"]):
        key, need = CALIBRATED[k], CALIBRATED_NEEDS.get(k)
        if need is not None and (need[0] in sup) != need[1]:
            return f"{k}, which the laws' supply laws do not take"
        if key in sup and not math.isclose(v, sup[key], rel_tol=1e-9):
            return f"{k} = {v:g} for constants.supply.{key} = {sup[key]:g}"
    return None


def _spans(law, box) -> bool:
    """A law's feature range is the range section's (the same runs' minima and maxima)."""
    return (law["low"].tolist() == [lo for lo, _ in box.values()]
            and law["high"].tolist() == [hi for _, hi in box.values()])


def _feature_needs(d):
    """The first feature whose input the file lacks, or None."""
    for f in d["features"]:
        if (f in GEOMETRY_FEATURES and f not in d["names"]) or \
                (f == "ln_Pi" and "supply" not in d["constants"]):
            return repr(f)
    return None


def _off_range(d):
    """The first law whose feature range is not the range section's, or None."""
    laws = [("flow.draw", d["flow"]["draw"], "features")] if d["flow"] else []
    laws += [(f"sumps.draws[{i}]", g, "features")
             for i, g in enumerate(d["sumps"]["draws"] if d["sumps"] else [])]
    laws += [(f"laws.{k}", g, "surface_features") for k, g in d["laws"].items()]
    for where, g, box in laws:
        if not _spans(g, d["range"][box]):
            return f"another for {where}"
    return None


def _wrong_kind(d):
    """The first response surface whose kind or transform is not its output's."""
    for k, g in d["laws"].items():
        kind, transform = DIMENSIONLESS[k]
        if g["kind"] != kind or transform not in (None, g["transform"]):
            return f"{g['kind']} {g['transform']} for {k}"
    return None


# groups of the flow and sump laws the response surfaces take after the features (files
# fitted before weakest_sump have sump_over_load alone)
SUMP_FEATURES = ("sump_over_load", "weakest_sump")

LAWS_FILE = Obj(
    {"format": Str((FORMAT,)), "degree": Int(ge=1, le=6), "flow_degree": Int(ge=1, le=6),
     "names": List(Str(tuple(k for k in PARAMETERS if k != "sommerfeld_number")), 1, True),
     "low": Vec(), "high": Vec(), "constants": CONSTANTS,
     "features": List(Str(FEATURES), 1, True), "flow": Maybe(FLOW_LAW), "sumps": Maybe(SUMP_LAW),
     "surface_features": List(Str(FEATURES + SUMP_FEATURES), 1, True),
     "n_fed": Int(ge=1),
     "laws": Map(Obj({"kind": Str(tuple(SYMBOLS)), **GROUP_LAW.fields}, rules=GROUP_LAW.rules),
                 tuple(DIMENSIONLESS)),
     "range": RANGE, "provenance": PROVENANCE, "base_hash": Str(hex_digits=64),
     "calibration": CALIBRATION},
    optional=("calibration",),
    rules=[
        Rule("low", "have one entry per name", lambda d: len(d["low"]) == len(d["names"])),
        Rule("high", "have one entry per name", lambda d: len(d["high"]) == len(d["names"])),
        Rule("range.parameters", "be the box [low, high] of each name, in the names' order",
             lambda d: list(d["range"]["parameters"]) == d["names"]
             and list(d["range"]["parameters"].values()) == np.column_stack(
                 [d["low"], d["high"]]).tolist()),
        Rule("features", "each have its parameter among names (and ln_Pi a supply)",
             lambda d: _feature_needs(d) is None, _feature_needs),
        Rule("range.features", "name the features, in order",
             lambda d: list(d["range"]["features"]) == d["features"]),
        Rule("surface_features", "be the features, then sump_over_load (and weakest_sump) "
                                 "where there is a flow law",
             lambda d: d["surface_features"] in (
                 [d["features"] + list(SUMP_FEATURES[:k]) for k in (1, 2)]
                 if d["flow"] is not None else [d["features"]])),
        Rule("range.surface_features", "name the surface features, in order",
             lambda d: list(d["range"]["surface_features"]) == d["surface_features"]),
        Rule("flow", "come with the sump laws and constants.supply (or all be absent)",
             lambda d: (d["flow"] is None) == (d["sumps"] is None)
             and (d["flow"] is None or "supply" in d["constants"])),
        Rule("flow.degree", "be flow_degree", lambda d: d["flow"] is None
             or d["flow"]["degree"] == d["flow_degree"]),
        Rule("range", "be each law's feature range (features for the flow and sump laws, "
                      "surface_features for the others)",
             lambda d: _off_range(d) is None, _off_range),
        Rule("sumps", "have the flow law's e, one draw per sump, and degree <= degree",
             lambda d: d["sumps"] is None
             or (d["sumps"]["e"] == d["flow"]["e"] and d["sumps"]["degree"] <= d["degree"]
                 and len(d["sumps"]["draws"]) == d["constants"]["supply"]["n_sumps"])),
        Rule("laws", "each have degree <= degree",
             lambda d: all(g["degree"] <= d["degree"] for g in d["laws"].values())),
        Rule("laws", "give each output its own kind and transform (see DIMENSIONLESS)",
             lambda d: _wrong_kind(d) is None, _wrong_kind),
        Rule("laws", "hold at least one law (or flow one)",
             lambda d: bool(d["laws"]) or d["flow"] is not None),
        Rule("n_fed", "be <= provenance.n_samples",
             lambda d: d["n_fed"] <= d["provenance"]["n_samples"]),
        Rule("provenance", "repeat degree and flow_degree where it has them",
             lambda d: all(d["provenance"].get(k, d[k]) == d[k]
                           for k in ("degree", "flow_degree"))),
        Rule("calibration", "come with a flow law", lambda d: "calibration" not in d
             or d["flow"] is not None),
        Rule("calibration.parameters", "be parameters of the laws' supply, at its values",
             lambda d: "calibration" not in d or _calibration_off(d) is None, _calibration_off),
    ])
