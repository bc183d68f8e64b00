"""Lubricant properties versus temperature.

Units are SI throughout: dynamic viscosity in Pa s, density in kg/m3,
specific heat in J/(kg K), thermal conductivity in W/(m K).  Temperatures at
the API are in degrees Celsius (``T_C``); the Walther law itself works in
kelvin (T_K = T_C + 273.15).  Kinematic viscosities of the grade data are in
cSt (= mm2/s).

Correlations
------------
* Kinematic viscosity: ASTM D341 (Walther) double-log law
  ``log10(log10(nu + 0.7)) = A - B log10(T_K)``, A and B fitted through the
  viscosities at 40 C and 100 C.  Alternatives: the exponential (Reynolds)
  law ``mu = mu0 exp(-beta (T - T0))`` and a temperature-independent fluid.
* Density: linear thermal expansion ``rho = rho15 (1 - alpha (T - 15))`` with
  alpha = 6.4e-4 1/K, typical of mineral oils.
* Specific heat and conductivity: the Cragoe correlations for petroleum oils
  (US Bureau of Standards, Misc. Publ. 97, 1929), in terms of the specific
  gravity s = rho15 / 1000:
  ``cp = (1684 + 3.39 T_C) / sqrt(s)`` and ``k = (0.1167 / s)(1 - 5.4e-4 T_C)``.

ISO VG presets (VI ~ 100 paraffinic mineral turbine oils).  nu40 is the grade
midpoint of ISO 3448; nu100 and rho15 are *typical* values, not normative:

=========  ===========  ============  ==============
grade      nu40 [cSt]   nu100 [cSt]   rho15 [kg/m3]
=========  ===========  ============  ==============
ISO VG22   22           4.3           862
ISO VG32   32           5.4           865
ISO VG46   46           6.8           870
ISO VG68   68           8.7           875
ISO VG100  100          11.3          880
=========  ===========  ============  ==============
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from tpjb.errors import ConfigError
from tpjb.schema import check_number as _real, unknown_key

ALPHA_MINERAL_1_K = 6.4e-4
_KELVIN = 273.15
_T_MIN_C, _T_MAX_C = -50.0, 300.0
# Physical ranges of a lubricant: from water's viscosity (0.66 cSt at 40 C) to well beyond the
# heaviest gear and cylinder oils (ISO VG3200, 3200 cSt); dynamic viscosity from a gas's
# (1.8e-5 Pa s) to a thousand times a cold heavy oil's. Beyond these the film equations
# are far outside the hydrodynamic regime they model.
NU40_RANGE_CST = (0.5, 1e5)
MU_RANGE_PA_S = (1e-5, 1e3)
GRADES = {  # name: (nu40 cSt, nu100 cSt, rho15 kg/m3)
    "ISO VG22": (22.0, 4.3, 862.0), "ISO VG32": (32.0, 5.4, 865.0),
    "ISO VG46": (46.0, 6.8, 870.0), "ISO VG68": (68.0, 8.7, 875.0),
    "ISO VG100": (100.0, 11.3, 880.0),
}


def _rho(value) -> float:
    return _real(value, "lubricant.density_kg_m3", 500.0, 1500.0)


def _temperature(T_C, field: str = "T_C"):
    """Validated temperature array (float64) and whether the input was scalar."""
    try:
        T = np.asarray(T_C, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{field}: must be numeric, got {T_C!r}") from None
    bad = ~(np.isfinite(T) & (T > _T_MIN_C) & (T < _T_MAX_C))
    if np.any(bad):
        raise ConfigError(f"{field}: must be finite and in ({_T_MIN_C:g}, {_T_MAX_C:g}) degC, "
                          f"got {float(T[bad].flat[0])!r}")
    return T, T.ndim == 0


def _out(x, scalar: bool):
    return float(x) if scalar else x


@dataclass(frozen=True)
class Lubricant:
    """A lubricant; build it with ``from_grade``, ``from_viscosity_points``,
    ``exponential`` or ``constant`` rather than directly.

    ``law`` is ``'walther'`` (uses ``walther_A``, ``walther_B``),
    ``'exponential'`` (uses ``mu0_Pa_s``, ``beta_1_K``, ``T0_C``) or
    ``'constant'`` (the exponential law with beta = 0 and no thermal expansion).
    """

    name: str
    law: str
    density15_kg_m3: float
    expansion_1_K: float = ALPHA_MINERAL_1_K
    walther_A: float = math.nan
    walther_B: float = math.nan
    mu0_Pa_s: float = math.nan
    beta_1_K: float = 0.0
    T0_C: float = 40.0

    def __post_init__(self):
        if self.law not in ("walther", "exponential", "constant"):
            raise ConfigError(f"lubricant.law: must be walther|exponential|constant, got {self.law!r}")

    @classmethod
    def from_viscosity_points(cls, nu40_cSt: float, nu100_cSt: float,
                              density15_kg_m3: float = 870.0, name: str | None = None) -> Lubricant:
        """Walther (ASTM D341) law through nu(40 C) and nu(100 C), in cSt."""
        nu40 = _real(nu40_cSt, "lubricant.nu40_cSt", *NU40_RANGE_CST, lo_ok=True)
        nu100 = _real(nu100_cSt, "lubricant.nu100_cSt", lo=0.3)  # Walther needs nu + 0.7 > 1
        if not nu40 > nu100:
            raise ConfigError(f"lubricant.nu40_cSt: must exceed nu100_cSt = {nu100!r}, got {nu40!r}")
        rho15 = _rho(density15_kg_m3)
        w40, w100 = (math.log10(math.log10(nu + 0.7)) for nu in (nu40, nu100))
        x40, x100 = math.log10(40.0 + _KELVIN), math.log10(100.0 + _KELVIN)
        B = (w40 - w100) / (x100 - x40)
        return cls(name=name or f"nu40={nu40:g} cSt, nu100={nu100:g} cSt", law="walther",
                   density15_kg_m3=rho15, walther_A=w40 + B * x40, walther_B=B)

    @classmethod
    def from_grade(cls, grade: str) -> Lubricant:
        """ISO VG preset; accepts e.g. 'ISO VG46', 'iso vg 46', 'VG46'."""
        key = "".join(str(grade).split()).upper()
        key = key[3:] if key.startswith("ISO") else key
        for label, (nu40, nu100, rho15) in GRADES.items():
            if key == label[4:].replace(" ", ""):
                return cls.from_viscosity_points(nu40, nu100, rho15, name=label)
        raise ConfigError(f"lubricant.grade: unknown grade {grade!r} (admissible: {', '.join(GRADES)})")

    @classmethod
    def exponential(cls, mu0_Pa_s: float, beta_1_K: float, T0_C: float,
                    density15_kg_m3: float = 870.0, name: str | None = None) -> Lubricant:
        """Exponential law mu = mu0 exp(-beta (T - T0)); mineral-oil thermal expansion."""
        mu0 = _real(mu0_Pa_s, "lubricant.mu0_Pa_s", *MU_RANGE_PA_S, lo_ok=True)
        beta = _real(beta_1_K, "lubricant.beta_1_K", 0.0, 1.0, lo_ok=True)
        T0 = _real(T0_C, "lubricant.T0_C", _T_MIN_C, _T_MAX_C)
        return cls(name=name or f"exponential mu0={mu0:g} Pa s, beta={beta:g} 1/K",
                   law="exponential", density15_kg_m3=_rho(density15_kg_m3),
                   mu0_Pa_s=mu0, beta_1_K=beta, T0_C=T0)

    @classmethod
    def constant(cls, viscosity_Pa_s: float, density_kg_m3: float, name: str | None = None) -> Lubricant:
        """Temperature-independent viscosity and density (for analytic tests)."""
        mu = _real(viscosity_Pa_s, "lubricant.viscosity_Pa_s", *MU_RANGE_PA_S, lo_ok=True)
        return cls(name=name or f"constant mu={mu:g} Pa s", law="constant",
                   density15_kg_m3=_rho(density_kg_m3), expansion_1_K=0.0, mu0_Pa_s=mu)

    def density(self, T_C):
        """Density [kg/m3]."""
        T, s = _temperature(T_C)
        return _out(self.density15_kg_m3 * (1.0 - self.expansion_1_K * (T - 15.0)), s)

    def _walther_nu(self, T):
        return 10.0 ** 10.0 ** (self.walther_A - self.walther_B * np.log10(T + _KELVIN)) - 0.7

    def viscosity(self, T_C):
        """Dynamic viscosity [Pa s]."""
        T, s = _temperature(T_C)
        if self.law == "walther":
            mu = self._walther_nu(T) * 1e-6 * self.density(T)
        else:
            mu = self.mu0_Pa_s * np.exp(-self.beta_1_K * (T - self.T0_C))
        return _out(mu, s)

    def kinematic_viscosity_cSt(self, T_C):
        """Kinematic viscosity [cSt = mm2/s]."""
        T, s = _temperature(T_C)
        if self.law == "walther":
            return _out(self._walther_nu(T), s)
        return _out(self.viscosity(T) / self.density(T) * 1e6, s)

    def dviscosity_dT(self, T_C):
        """Analytic derivative of the dynamic viscosity [Pa s / K]."""
        T, s = _temperature(T_C)
        if self.law == "walther":
            T_K = T + _KELVIN
            L = 10.0 ** (self.walther_A - self.walther_B * np.log10(T_K))  # log10(nu + 0.7)
            Z = 10.0 ** L
            dnu = -self.walther_B * Z * L * math.log(10.0) / T_K
            nu = Z - 0.7
            d = 1e-6 * (dnu * self.density(T) - nu * self.density15_kg_m3 * self.expansion_1_K)
        else:
            d = -self.beta_1_K * self.viscosity(T)
        return _out(d, s)

    def specific_heat(self, T_C):
        """Specific heat [J/(kg K)], Cragoe correlation."""
        T, s = _temperature(T_C)
        return _out((1684.0 + 3.39 * T) / math.sqrt(self.density15_kg_m3 / 1000.0), s)

    def conductivity(self, T_C):
        """Thermal conductivity [W/(m K)], Cragoe correlation."""
        T, s = _temperature(T_C)
        return _out(0.1167 / (self.density15_kg_m3 / 1000.0) * (1.0 - 5.4e-4 * T), s)


_FAMILIES = {  # family: (required keys, optional keys besides 'name')
    "grade": (("grade",), ()),
    "walther": (("nu40_cSt", "nu100_cSt"), ("density_kg_m3",)),
    "constant": (("viscosity_Pa_s", "density_kg_m3"), ()),
    "exponential": (("mu0_Pa_s", "beta_1_K", "T0_C"), ("density_kg_m3",)),
}
_KEYS = ("name", "grade", "nu40_cSt", "nu100_cSt", "viscosity_Pa_s", "mu0_Pa_s", "beta_1_K",
         "T0_C", "density_kg_m3")
_CHOICES = "grade | nu40_cSt+nu100_cSt | viscosity_Pa_s+density_kg_m3 | mu0_Pa_s+beta_1_K+T0_C"


def make_lubricant(table: dict) -> Lubricant:
    """Build a Lubricant from the ``[lubricant]`` config table (a dict)."""
    if not isinstance(table, dict):
        raise ConfigError(f"lubricant: must be a table, got {type(table).__name__}")
    for key in table:
        if key not in _KEYS:
            unknown_key("lubricant", key, _KEYS)
    given = {f: keys for f, (req, _) in _FAMILIES.items()
             if (keys := [k for k in req if k in table and k != "density_kg_m3"])}
    if len(given) != 1:
        what = ("mixed keys " + ", ".join(k for keys in given.values() for k in keys)) if given \
            else "no viscosity specification"
        raise ConfigError(f"lubricant: {what}; give exactly one of {_CHOICES}")
    (family, keys), = given.items()
    required, optional = _FAMILIES[family]
    lead = keys[0]
    for key in required:
        if key not in table:
            raise ConfigError(f"lubricant.{key}: required with {lead}")
    for key in table:
        if key != "name" and key not in required + optional:
            raise ConfigError(f"lubricant.{key}: not admissible with {lead} (use one of {_CHOICES})")
    name = table.get("name")
    if name is not None and not isinstance(name, str):
        raise ConfigError(f"lubricant.name: must be a string, got {name!r}")
    if family == "grade":
        if not isinstance(table["grade"], str):
            raise ConfigError(f"lubricant.grade: must be a string (admissible: {', '.join(GRADES)})")
        lub = Lubricant.from_grade(table["grade"])
        return lub if name is None else replace(lub, name=name)
    num = {k: _real(v, f"lubricant.{k}") for k, v in table.items() if k != "name"}
    if family == "walther":
        return Lubricant.from_viscosity_points(num["nu40_cSt"], num["nu100_cSt"],
                                               num.get("density_kg_m3", 870.0), name=name)
    if family == "constant":
        return Lubricant.constant(num["viscosity_Pa_s"], num["density_kg_m3"], name=name)
    return Lubricant.exponential(num["mu0_Pa_s"], num["beta_1_K"], num["T0_C"],
                                 num.get("density_kg_m3", 870.0), name=name)
