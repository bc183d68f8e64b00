"""Elements of a lube-oil network: pumps, valves, orifices, pipes, filter, cooler, bearings.

Every element is a branch between two nodes and writes its law as CasADi expressions, smooth
everywhere a Newton or interior-point step may go (no kinks, no NaN derivative at zero flow
or zero pressure difference).

Units: SI inside the laws (Pa, m3/s, kg/m3, Pa s, W, degC). Each element returns residuals
already scaled to order one: pressure-form laws in bar (``P_SCALE``), flow-form laws in l/min
(``Q_SCALE``). Pressures are gauge (relative to the environment).

The branch state an element sees (``Port``):

* ``dp`` the driving pressure from the ``from`` node to the ``to`` node, elevation included:
  ``p_from - p_to + rho g (z_from - z_to)`` [Pa];
* ``q`` its volumetric flows [m3/s], positive from ``from`` to ``to``, and ``x`` its internal
  pressures [Pa] (a bearing behind a restrictor orifice has one);
* oil properties at the ``from`` node's temperature (the upstream one in normal operation).

Smoothing (the ``eps`` values are far below working pressures and flows, so the laws are
exact to ~1e-8 there):

* signed square root ``sroot(dp) = dp / (dp^2 + eps^2)^(1/4)``: the orifice law
  ``Q = Cd A sqrt(2 |dp| / rho) sign(dp)``, relative error ``eps^2 / (4 dp^2)``, slope
  ``eps^-1/2`` at zero instead of infinity;
* ``smax0(x) = (x + sqrt(x^2 + eps^2)) / 2`` for max(x, 0), ``clamp01`` for valve openings;
* the pipe's friction factor blends Hagen-Poiseuille and Blasius by a logistic weight in the
  Reynolds number (centre 2300, width 100).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca

from tpjb.errors import ConfigError
from tpjb.schema import check_number
from tpjb.surrogates.protocol import casadi_of, load_surrogate

from .oil import Oil

G = 9.80665                 # m/s2
P_SCALE = 1e5               # Pa per bar: pressure unknowns and pressure-form residuals
Q_SCALE = 1.0 / 60000.0     # m3/s per l/min: flow unknowns and flow-form residuals
T_SCALE = 100.0             # K per temperature unit of the unknowns
EPS_PA = 10.0               # smoothing of the signed square root [Pa]
EPS_Q = 1e-3 * Q_SCALE      # smoothing of |q| and max(q, 0) [m3/s] (0.001 l/min)
EPS_OPEN = 0.02             # smoothing of valve openings (fraction of the stroke)
N_CR = 256                  # exponent of the cooler's smooth max of the capacity rates


def sroot(dp, eps=EPS_PA):
    """Smooth sign(dp) sqrt(|dp|) (module docstring)."""
    return dp / (dp * dp + eps * eps) ** 0.25


def sabs(x, eps):
    return ca.sqrt(x * x + eps * eps)


def smax0(x, eps):
    return 0.5 * (x + ca.sqrt(x * x + eps * eps))


def clamp01(x, eps=EPS_OPEN):
    """Smooth min(max(x, 0), 1)."""
    return smax0(x, eps) - smax0(x - 1.0, eps)


def orifice_flow(CdA, dp, rho):
    """Ideal orifice: Q = Cd A sqrt(2 dp / rho), signed and smoothed [m3/s]."""
    return CdA * ca.sqrt(2.0 / rho) * sroot(dp)


def circle_area(d):
    return math.pi / 4.0 * d * d


@dataclass
class Port:
    """What an element's law sees of its branch (module docstring)."""

    dp: object
    p_from: object
    p_to: object
    T_from: object
    T_to: object
    q: list
    x: list
    par: dict
    oil: Oil
    rho: object
    mu: object
    cp: object


# -- reading TOML tables ---------------------------------------------------------------------
class Table:
    """A TOML table being read: typed access with one-line errors naming ``where.key``."""

    def __init__(self, data, where: str):
        if not isinstance(data, dict):
            raise ConfigError(f"{where}: must be a table, got {type(data).__name__}")
        self.data, self.where, self.used = data, where, set()

    def num(self, key, default=None, lo=-math.inf, hi=math.inf, lo_ok=False) -> float:
        self.used.add(key)
        if key not in self.data:
            if default is None:
                raise ConfigError(f"{self.where}.{key}: required")
            return float(default)
        return check_number(self.data[key], f"{self.where}.{key}", lo, hi, lo_ok)

    def str(self, key, default=None, choices=None) -> str:
        self.used.add(key)
        v = self.data.get(key, default)
        if v is None:
            raise ConfigError(f"{self.where}.{key}: required")
        if not isinstance(v, str) or (choices is not None and v not in choices):
            adm = f" (admissible: {', '.join(choices)})" if choices else ""
            raise ConfigError(f"{self.where}.{key}: must be a string{adm}, got {v!r}")
        return v

    def flag(self, key, default=False) -> bool:
        self.used.add(key)
        v = self.data.get(key, default)
        if not isinstance(v, bool):
            raise ConfigError(f"{self.where}.{key}: must be true or false, got {v!r}")
        return v

    def sub(self, key, required=False):
        self.used.add(key)
        if key not in self.data:
            if required:
                raise ConfigError(f"{self.where}.{key}: required (a table)")
            return None
        return Table(self.data[key], f"{self.where}.{key}")

    def done(self):
        extra = [k for k in self.data if k not in self.used]
        if extra:
            raise ConfigError(f"{self.where}: unknown key {extra[0]!r} (admissible: "
                              f"{', '.join(sorted(self.used))})")


# -- elements --------------------------------------------------------------------------------
class Element:
    """Base of the branch laws. ``parameters`` are the values a case or the optimiser may set
    (name: default); the law reads them from ``Port.par``."""

    kind = ""
    n_flows = 1
    n_internal = 0
    flow_names = ("",)

    def parameters(self) -> dict:
        return {}

    def residuals(self, s: Port) -> list:
        raise NotImplementedError

    def outlet_temperatures(self, s: Port) -> list:
        return [s.T_from] * self.n_flows

    def outputs(self, s: Port) -> dict:
        return {}


@dataclass
class Orifice(Element):
    """Sharp-edged orifice(s): Q = n Cd (pi d^2 / 4) sqrt(2 dp / rho)."""

    diameter_m: float
    Cd: float = 0.61
    n_holes: int = 1
    kind = "orifice"

    @classmethod
    def read(cls, t: Table):
        return cls(t.num("diameter_m", lo=0.0, hi=1.0), t.num("Cd", 0.61, 0.0, 1.0, True),
                   int(t.num("n_holes", 1, 1, 1000, True)))

    def parameters(self):
        return {"diameter_m": self.diameter_m}

    def residuals(self, s):
        CdA = self.n_holes * self.Cd * circle_area(s.par["diameter_m"])
        return [(s.q[0] - orifice_flow(CdA, s.dp, s.rho)) / Q_SCALE]


@dataclass
class Pipe(Element):
    """Straight pipe: friction by Hagen-Poiseuille (laminar) and Blasius (turbulent) blended
    by the Reynolds number; the elevation head is in the driving pressure of every branch."""

    length_m: float
    diameter_m: float
    kind = "pipe"

    @classmethod
    def read(cls, t: Table):
        return cls(t.num("length_m", lo=0.0), t.num("diameter_m", lo=0.0, hi=2.0))

    def friction_dp(self, q, rho, mu):
        """Friction pressure drop [Pa] at flow q [m3/s]."""
        D, L = self.diameter_m, self.length_m
        v = q / circle_area(D)
        speed = sabs(v, EPS_Q / circle_area(D))
        Re = rho * speed * D / mu
        laminar = 32.0 * mu * L * v / D ** 2            # f = 64 / Re, exactly
        turbulent = 0.3164 * Re ** -0.25 * L / D * 0.5 * rho * v * speed
        w = 1.0 / (1.0 + ca.exp(-(Re - 2300.0) / 100.0))
        return (1.0 - w) * laminar + w * turbulent

    def residuals(self, s):
        return [(s.dp - self.friction_dp(s.q[0], s.rho, s.mu)) / P_SCALE]

    def outputs(self, s):
        v = s.q[0] / circle_area(self.diameter_m)
        return {"reynolds": s.rho * sabs(v, 1e-12) * self.diameter_m / s.mu}


@dataclass
class Filter(Element):
    """Filter: dp linear in flow (laminar media), proportional to the viscosity and to the
    clogging factor (1 = clean)."""

    dp_rated_Pa: float
    rated_flow_l_min: float
    rated_temperature_C: float = 40.0
    clogging: float = 1.0
    kind = "filter"

    @classmethod
    def read(cls, t: Table):
        return cls(t.num("dp_rated_Pa", lo=0.0), t.num("rated_flow_l_min", lo=0.0),
                   t.num("rated_temperature_C", 40.0, -50.0, 300.0),
                   t.num("clogging", 1.0, 1.0, 1000.0, True))

    def parameters(self):
        return {"clogging": self.clogging}

    def residuals(self, s):
        mu_r = s.oil.viscosity(self.rated_temperature_C)
        R = self.dp_rated_Pa / (self.rated_flow_l_min * Q_SCALE)
        return [(s.dp - s.par["clogging"] * R * s.mu / mu_r * s.q[0]) / P_SCALE]


class _OpeningValve(Element):
    """A valve whose open fraction ``_opening(s)`` sets its area (a closed valve keeps
    ``leak_fraction`` of it); orifice law through that area."""

    def residuals(self, s):
        opening = self._opening(s)
        A = circle_area(self.diameter_m) * (self.leak_fraction + (1 - self.leak_fraction) * opening)
        return [(s.q[0] - orifice_flow(self.Cd * A, s.dp, s.rho)) / Q_SCALE]

    def outputs(self, s):
        return {"opening": self._opening(s)}


@dataclass
class CheckValve(_OpeningValve):
    """Check valve: its area opens smoothly from the cracking pressure over ``opening_band_Pa``
    (a closed valve keeps ``leak_fraction`` of its area); orifice law through that area."""

    diameter_m: float
    cracking_pressure_Pa: float = 2e4
    opening_band_Pa: float = 5e4
    Cd: float = 0.61
    leak_fraction: float = 1e-6
    kind = "check_valve"

    @classmethod
    def read(cls, t: Table):
        return cls(t.num("diameter_m", lo=0.0, hi=1.0), t.num("cracking_pressure_Pa", 2e4, 0.0, lo_ok=True),
                   t.num("opening_band_Pa", 5e4, 0.0), t.num("Cd", 0.61, 0.0, 1.0, True),
                   t.num("leak_fraction", 1e-6, 0.0, 1.0))

    def _opening(self, s):
        return clamp01((s.dp - self.cracking_pressure_Pa) / self.opening_band_Pa)


@dataclass
class ReliefValve(_OpeningValve):
    """Relief valve: opens proportionally from ``set_pressure_Pa`` (driving pressure) to full
    opening ``opening_band_Pa`` above it; orifice law through the open area."""

    diameter_m: float
    set_pressure_Pa: float
    opening_band_Pa: float = 1e5
    Cd: float = 0.61
    leak_fraction: float = 1e-6
    kind = "relief_valve"

    @classmethod
    def read(cls, t: Table):
        return cls(t.num("diameter_m", lo=0.0, hi=1.0), t.num("set_pressure_Pa", lo=0.0),
                   t.num("opening_band_Pa", 1e5, 0.0), t.num("Cd", 0.61, 0.0, 1.0, True),
                   t.num("leak_fraction", 1e-6, 0.0, 1.0))

    def parameters(self):
        return {"set_pressure_Pa": self.set_pressure_Pa}

    def _opening(self, s):
        return clamp01((s.dp - s.par["set_pressure_Pa"]) / self.opening_band_Pa)



@dataclass
class PressureControlValve(Element):
    """Self-regulated pressure-reducing valve: the opening falls proportionally from full at
    ``setpoint - band`` to shut at ``setpoint`` of the downstream pressure, with a fixed
    bypass orifice in parallel (seed section 6.1)."""

    diameter_m: float
    setpoint_Pa: float
    band_Pa: float = 5e4
    Cd: float = 0.61
    bypass_diameter_m: float = 0.0
    leak_fraction: float = 1e-6
    kind = "pressure_control_valve"

    @classmethod
    def read(cls, t: Table):
        return cls(t.num("diameter_m", lo=0.0, hi=1.0), t.num("setpoint_Pa", lo=0.0),
                   t.num("band_Pa", 5e4, 0.0), t.num("Cd", 0.61, 0.0, 1.0, True),
                   t.num("bypass_diameter_m", 0.0, 0.0, 1.0, True), t.num("leak_fraction", 1e-6, 0.0, 1.0))

    def parameters(self):
        return {"setpoint_Pa": self.setpoint_Pa}

    def _opening(self, s):
        return clamp01((s.par["setpoint_Pa"] - s.p_to) / self.band_Pa)

    def residuals(self, s):
        A = circle_area(self.diameter_m) * (self.leak_fraction + (1 - self.leak_fraction) * self._opening(s))
        CdA = self.Cd * (A + circle_area(self.bypass_diameter_m))
        return [(s.q[0] - orifice_flow(CdA, s.dp, s.rho)) / Q_SCALE]

    def outputs(self, s):
        return {"opening": self._opening(s)}


@dataclass
class Pump(Element):
    """Common part of the pumps: the speed is a parameter in a steady case and a state in the
    dynamic model (first-order rundown and start with their time constants)."""

    rated_speed_rpm: float
    speed_rpm: float
    rundown_time_s: float
    start_time_s: float

    def parameters(self):
        return {"speed_rpm": self.speed_rpm}

    @staticmethod
    def read_speed(t: Table):
        n0 = t.num("rated_speed_rpm", lo=0.0)
        return dict(rated_speed_rpm=n0, speed_rpm=t.num("speed_rpm", n0, 0.0, lo_ok=True),
                    rundown_time_s=t.num("rundown_time_s", 2.0, 0.0),
                    start_time_s=t.num("start_time_s", 1.0, 0.0))

    def power_W(self, s):
        return -s.dp * s.q[0]  # hydraulic power: pressure rise (elevation included) times flow


@dataclass
class CentrifugalPump(Pump):
    """Centrifugal pump: head H = a0 s^2 + a1 Q s + a2 Q|Q| with s = speed / rated speed
    (affinity laws); the pressure rise is rho g H."""

    a0_m: float = 0.0
    a1_s_m2: float = 0.0
    a2_s2_m5: float = 0.0
    kind = "centrifugal_pump"

    @classmethod
    def read(cls, t: Table):
        return cls(**cls.read_speed(t), a0_m=t.num("a0_m", lo=0.0), a1_s_m2=t.num("a1_s_m2", 0.0),
                   a2_s2_m5=t.num("a2_s2_m5", hi=0.0))

    def head_m(self, q, speed):
        s = speed / self.rated_speed_rpm
        return self.a0_m * s * s + self.a1_s_m2 * q * s + self.a2_s2_m5 * q * sabs(q, EPS_Q)

    def residuals(self, s):
        return [(s.dp + s.rho * G * self.head_m(s.q[0], s.par["speed_rpm"])) / P_SCALE]

    def outputs(self, s):
        return {"power_W": self.power_W(s)}


@dataclass
class DisplacementPump(Pump):
    """Positive-displacement pump: Q = Q_rated s - slip, the slip laminar (proportional to the
    pressure rise over the viscosity), ``slip_l_min`` at ``slip_pressure_Pa`` and
    ``rated_temperature_C``."""

    rated_flow_l_min: float = 0.0
    slip_l_min: float = 0.0
    slip_pressure_Pa: float = 1e6
    rated_temperature_C: float = 40.0
    kind = "displacement_pump"

    @classmethod
    def read(cls, t: Table):
        return cls(**cls.read_speed(t), rated_flow_l_min=t.num("rated_flow_l_min", lo=0.0),
                   slip_l_min=t.num("slip_l_min", 0.0, 0.0, lo_ok=True),
                   slip_pressure_Pa=t.num("slip_pressure_Pa", 1e6, 0.0),
                   rated_temperature_C=t.num("rated_temperature_C", 40.0, -50.0, 300.0))

    def residuals(self, s):
        n = s.par["speed_rpm"] / self.rated_speed_rpm
        slip = self.slip_l_min * (-s.dp) / self.slip_pressure_Pa * s.oil.viscosity(self.rated_temperature_C) / s.mu
        return [(s.q[0] / Q_SCALE - (self.rated_flow_l_min * n - slip))]

    def outputs(self, s):
        return {"power_W": self.power_W(s)}


@dataclass
class Cooler(Element):
    """Oil/water counterflow cooler: heat duty by effectiveness-NTU, pressure drop quadratic in
    flow (``dp_rated_Pa`` at ``rated_flow_l_min``)."""

    UA_W_K: float
    water_flow_kg_s: float
    water_temperature_C: float
    dp_rated_Pa: float
    rated_flow_l_min: float
    water_cp_J_kgK: float = 4180.0
    kind = "cooler"

    @classmethod
    def read(cls, t: Table):
        return cls(t.num("UA_W_K", lo=0.0), t.num("water_flow_kg_s", lo=0.0),
                   t.num("water_temperature_C", lo=-50.0, hi=300.0), t.num("dp_rated_Pa", lo=0.0, lo_ok=True),
                   t.num("rated_flow_l_min", lo=0.0), t.num("water_cp_J_kgK", 4180.0, 0.0))

    def parameters(self):
        return {"water_temperature_C": self.water_temperature_C}

    def pressure_drop(self, q):
        return self.dp_rated_Pa * q * sabs(q, EPS_Q) / (self.rated_flow_l_min * Q_SCALE) ** 2

    def cooling_K(self, q, T_in, rho, cp, T_water):
        """Oil temperature drop [K] across the cooler at oil flow q [m3/s], inlet T_in.

        The law is even in q: oil crossing the cooler either way meets the same exchanger
        (capacity rate rho cp |q|), and the energy balance uses this drop only for the flow
        leaving the ``to`` end. The heat removed, rho cp |q| dT, never exceeds
        C_min (T_in - T_water)."""
        C_oil = rho * cp * sabs(q, EPS_Q)
        C_w = self.water_flow_kg_s * self.water_cp_J_kgK
        # max by a p-norm of the capacity rates normalised by their sum (no overflow) and min
        # = C_oil C_w / max: both strictly positive, so the exponent below stays negative at
        # any flow, and Cr = C_min / C_max <= 2^(-2 / N_CR) < 1, where the counterflow formula
        # is regular. The p-norm is exact to ratio^N_CR / N_CR (2e-5 at a ratio of 0.98, 1e-42
        # at 0.7); at equal rates it overstates C_max by 2^(1 / N_CR) - 1 = 0.27 %.
        total = C_oil + C_w
        C_max = total * ((C_oil / total) ** N_CR + (C_w / total) ** N_CR) ** (1.0 / N_CR)
        Cr = C_oil * C_w / C_max ** 2
        e = ca.exp(-self.UA_W_K * C_max / (C_oil * C_w) * (1.0 - Cr))
        effectiveness = (1.0 - e) / (1.0 - Cr * e)
        return effectiveness * C_w / C_max * (T_in - T_water)

    def residuals(self, s):
        return [(s.dp - self.pressure_drop(s.q[0])) / P_SCALE]

    def outlet_temperatures(self, s):
        return [s.T_from - self.cooling_K(s.q[0], s.T_from, s.rho, s.cp, s.par["water_temperature_C"])]

    def outputs(self, s):
        dT = self.cooling_K(s.q[0], s.T_from, s.rho, s.cp, s.par["water_temperature_C"])
        return {"duty_W": s.rho * s.cp * s.q[0] * dT}


@dataclass
class TemperatureControlValve(Element):
    """3-way temperature control valve: a port of area A x to the cooler and one of area
    A (1 - x) to a bypass orifice, both paths rejoining at the ``to`` node. The position x is
    proportional to the temperature measured there: x = 1/2 + (T_to - setpoint) / band
    (clamped), so hotter oil goes through the cooler. Flows: ``cooler`` and ``bypass``."""

    cooler: Cooler
    port_diameter_m: float
    bypass_diameter_m: float
    setpoint_C: float
    band_K: float = 10.0
    Cd: float = 0.61
    leak_fraction: float = 1e-3
    kind = "temperature_control_valve"
    n_flows = 2
    flow_names = ("cooler", "bypass")

    @classmethod
    def read(cls, t: Table):
        cooler = Cooler.read(t.sub("cooler", required=True))
        return cls(cooler, t.num("port_diameter_m", lo=0.0, hi=1.0), t.num("bypass_diameter_m", lo=0.0, hi=1.0),
                   t.num("setpoint_C", lo=-50.0, hi=300.0), t.num("band_K", 10.0, 0.0),
                   t.num("Cd", 0.61, 0.0, 1.0, True), t.num("leak_fraction", 1e-3, 0.0, 1.0))

    def parameters(self):
        return {"setpoint_C": self.setpoint_C, "water_temperature_C": self.cooler.water_temperature_C}

    def position(self, s):
        return clamp01(0.5 + (s.T_to - s.par["setpoint_C"]) / self.band_K)

    def residuals(self, s):
        x = self.position(s)
        A = circle_area(self.port_diameter_m)
        lk = self.leak_fraction
        CdA_c = self.Cd * A * (lk + (1 - lk) * x)
        CdA_b = self.Cd * A * (lk + (1 - lk) * (1 - x))
        CdA_o = self.Cd * circle_area(self.bypass_diameter_m)

        def throttle(q, CdA):  # orifice law solved for dp
            return s.rho * q * sabs(q, EPS_Q) / (2.0 * CdA ** 2)

        q_c, q_b = s.q
        return [(s.dp - throttle(q_c, CdA_c) - self.cooler.pressure_drop(q_c)) / P_SCALE,
                (s.dp - throttle(q_b, CdA_b) - throttle(q_b, CdA_o)) / P_SCALE]

    def outlet_temperatures(self, s):
        dT = self.cooler.cooling_K(s.q[0], s.T_from, s.rho, s.cp, s.par["water_temperature_C"])
        return [s.T_from - dT, s.T_from]

    def outputs(self, s):
        dT = self.cooler.cooling_K(s.q[0], s.T_from, s.rho, s.cp, s.par["water_temperature_C"])
        return {"position": self.position(s), "duty_W": s.rho * s.cp * s.q[0] * dT}


# -- bearings --------------------------------------------------------------------------------
SET_BY_NETWORK = ("speed_rpm", "load_N", "supply_pressure_Pa", "supply_temperature_C")


@dataclass
class Bearing(Element):
    """A bearing between its inlet node and its drain, optionally behind a supply restrictor
    orifice (one internal pressure: the bearing's supply pressure). The bearing law gives the
    supply flow from the gauge supply pressure above the drain, the inlet temperature, the
    speed and the load. The oil leaves (``drain_temperature_C``) heated by H / (rho cp Q), H the
    heat the law says the oil carries (``oil_heat_W``, else ``power_loss_W``), or at the
    law's ``outlet_temperature_C``.

    Limits (used by ``simulate`` and ``optimise``): ``min_flow_l_min``, and where the law
    provides them ``max_pad_temperature_C`` and ``min_film_thickness_m``."""

    speed_rpm: float = 3000.0
    load_N: float = 0.0
    restrictor_diameter_m: float | None = None
    restrictor_Cd: float = 0.61
    min_flow_l_min: float = 0.0
    max_pad_temperature_C: float | None = None
    min_film_thickness_m: float | None = None

    @property
    def n_internal(self):
        return 0 if self.restrictor_diameter_m is None else 1

    def read_common(self, t: Table):
        self.speed_rpm = t.num("speed_rpm", 3000.0, 0.0, lo_ok=True)
        self.load_N = t.num("load_N", 0.0, 0.0, lo_ok=True)
        if "restrictor_diameter_m" in t.data:
            self.restrictor_diameter_m = t.num("restrictor_diameter_m", lo=0.0, hi=1.0)
        self.restrictor_Cd = t.num("restrictor_Cd", 0.61, 0.0, 1.0, True)
        self.min_flow_l_min = t.num("min_flow_l_min", 0.0, 0.0, lo_ok=True)
        if "max_pad_temperature_C" in t.data:
            self.max_pad_temperature_C = t.num("max_pad_temperature_C", lo=-50.0, hi=300.0)
        if "min_film_thickness_m" in t.data:
            self.min_film_thickness_m = t.num("min_film_thickness_m", lo=0.0)
        return self

    @property
    def sizing_parameter(self) -> str | None:
        """The parameter the optimiser sizes: the restrictor, else the orifice holes."""
        return "restrictor_diameter_m" if self.restrictor_diameter_m is not None else None

    def parameters(self):
        p = {"speed_rpm": self.speed_rpm, "load_N": self.load_N}
        if self.restrictor_diameter_m is not None:
            p["restrictor_diameter_m"] = self.restrictor_diameter_m
        return p

    def supply_pressure(self, s):
        return s.dp if self.restrictor_diameter_m is None else s.x[0]

    def law(self, s, p_supply) -> dict:
        """Outputs of the bearing law at supply pressure p_supply; 'supply_flow_m3_s' required."""
        raise NotImplementedError

    def residuals(self, s):
        p_b = self.supply_pressure(s)
        r = [(s.q[0] - self.law(s, p_b)["supply_flow_m3_s"]) / Q_SCALE]
        if self.restrictor_diameter_m is not None:
            CdA = self.restrictor_Cd * circle_area(s.par["restrictor_diameter_m"])
            r.append((s.q[0] - orifice_flow(CdA, s.dp - p_b, s.rho)) / Q_SCALE)
        return r

    def outlet_temperatures(self, s):
        return [self._drain_temperature(s, self.law(s, self.supply_pressure(s)))]

    @staticmethod
    def _drain_temperature(s, out):
        # the heat the oil carries (a thermal law's share of the power loss, else all of it)
        heat = out.get("oil_heat_W", out.get("power_loss_W"))
        if heat is not None:
            # even in q (as the cooler): the friction heat goes into the oil that crosses the
            # bearing, bounded by P / (rho cp EPS_Q) where next to nothing crosses it
            return s.T_from + heat / (s.rho * s.cp * sabs(s.q[0], EPS_Q))
        return out.get("outlet_temperature_C", s.T_from)

    def outputs(self, s):
        p_b = self.supply_pressure(s)
        out = dict(self.law(s, p_b))
        out["drain_temperature_C"] = self._drain_temperature(s, out)
        out["supply_pressure_Pa"] = p_b
        out["supply_temperature_C"] = s.T_from
        out["flow_l_min"] = s.q[0] / Q_SCALE
        return out


@dataclass
class OrificeBearing(Bearing):
    """The ideal-orifice bearing (seed eq 1.9): n_holes Cd (pi d^2/4) sqrt(2 p_s / rho)."""

    diameter_m: float = 0.0
    n_holes: int = 1
    Cd: float = 0.61
    kind = "orifice"

    @classmethod
    def read(cls, t: Table):
        b = cls(diameter_m=t.num("diameter_m", lo=0.0, hi=1.0), n_holes=int(t.num("n_holes", 1, 1, 1000, True)),
                Cd=t.num("Cd", 0.61, 0.0, 1.0, True))
        return b.read_common(t)

    @property
    def sizing_parameter(self):
        return super().sizing_parameter or "diameter_m"

    def parameters(self):
        return {**super().parameters(), "diameter_m": self.diameter_m}

    def law(self, s, p_supply):
        CdA = self.n_holes * self.Cd * circle_area(s.par["diameter_m"])
        return {"supply_flow_m3_s": orifice_flow(CdA, p_supply, s.rho)}


@dataclass
class SurrogateBearing(Bearing):
    """A bearing law given as a ``casadi.Function`` with named scalar inputs (a subset of
    ``SET_BY_NETWORK`` plus values fixed in ``[bearing.fixed]``) and named outputs, of which
    ``supply_flow_m3_s`` is required.

    The function is evaluated at p_eff = smooth max(p, min_pressure_Pa) and its flow scaled
    by the orifice law's sroot(p) / sqrt(p_eff), so that a Newton step through zero or
    negative supply pressure stays finite. At p >= 100 min_pressure_Pa, p_eff exceeds p by
    less than 3e-7 relative (the smoothing width is 0.1 min_pressure_Pa)."""

    function: object = None
    fixed: dict = field(default_factory=dict)
    file: str = ""
    min_pressure_Pa: float = 1e3
    bounds: dict | None = None   # training box {input: (low, high)} of a Surrogate (.npz, .json)
    case: str | None = None      # the full-model case of the bearing (verification of optima)
    kind = "surrogate"

    @classmethod
    def read(cls, t: Table, root, where):
        from pathlib import Path

        path = Path(root) / t.str("file")
        f, bounds = load_bearing_function(path, f"{where}.file",
                                          t.flag("allow_external_code"))
        fixed_t = t.sub("fixed")
        fixed = {} if fixed_t is None else {k: fixed_t.num(k) for k in fixed_t.data}
        b = cls._checked(f, bounds, where, fixed, path.name, file=str(path),
                         min_pressure_Pa=t.num("min_pressure_Pa", 1e3, 0.0))
        if "case" in t.data:
            case = Path(root) / t.str("case")
            if not case.is_file():
                raise ConfigError(f"{where}.case: the full-model case file {case} does not exist")
            b.case = str(case)
        return b.read_common(t)

    @classmethod
    def of(cls, law, where: str = "bearing", fixed=None, **options) -> "SurrogateBearing":
        """The element of a bearing law in Python: a ``Surrogate`` (its ``to_casadi`` and
        training box) or a bare ``casadi.Function``; ``fixed`` and ``options`` as the fields
        (``[bearing]`` gives them in a network file)."""
        f, bounds = bearing_function(law, f"{where}.file")
        return cls._checked(f, bounds, where, dict(fixed or {}), type(law).__name__, **options)

    @classmethod
    def _checked(cls, f, bounds, where, fixed, label, **options) -> "SurrogateBearing":
        """The element of the function ``f`` (named ``label`` in errors), its inputs those the
        network sets and ``fixed``, its outputs with ``supply_flow_m3_s``."""
        names = f.name_in()
        missing = [k for k in names if k not in SET_BY_NETWORK and k not in fixed]
        if missing:
            raise ConfigError(f"{where}.fixed: the bearing law {label} has input(s) "
                              f"{', '.join(missing)} that the network does not set (it sets "
                              f"{', '.join(SET_BY_NETWORK)}); give them under [bearing.fixed]")
        unused = [k for k in fixed if k not in names]
        if unused:
            raise ConfigError(f"{where}.fixed.{unused[0]}: not an input of {label} "
                              f"(inputs: {', '.join(names)})")
        if "supply_flow_m3_s" not in f.name_out():
            raise ConfigError(f"{where}.file: the bearing law {label} has no output "
                              f"'supply_flow_m3_s' (outputs: {', '.join(f.name_out())})")
        return cls(function=f, fixed=fixed, bounds=bounds, **options)

    def law(self, s, p_supply):
        f = self.function
        p_min = self.min_pressure_Pa
        d = 0.1 * p_min
        p_eff = 0.5 * (p_supply + p_min + ca.sqrt((p_supply - p_min) ** 2 + d * d))  # smooth max
        values = {"speed_rpm": s.par["speed_rpm"], "load_N": s.par["load_N"],
                  "supply_pressure_Pa": p_eff, "supply_temperature_C": s.T_from, **self.fixed}
        res = f.call({k: values[k] for k in f.name_in()})
        out = {k: v for k, v in res.items() if v.numel() == 1}
        if "supply_pressure_Pa" in f.name_in():
            # the calibrated laws' flow uncertainty (supply_flow_std_m3_s) scales with the flow
            for k in ("supply_flow_m3_s", "supply_flow_std_m3_s"):
                if k in out:
                    out[k] = out[k] * sroot(p_supply) / ca.sqrt(p_eff)
        return out


def load_bearing_function(path, where: str, allow_external: bool = False):
    """The casadi.Function of a bearing law file (.casadi, .npz ROM, .json law) and the
    training box of its inputs where the file knows it (``surrogates.protocol``)."""
    return bearing_function(load_surrogate(path, where, allow_external), where)


def bearing_function(law, where: str):
    """(casadi.Function in SX with scalar inputs, training box or None) of a bearing law: a
    ``Surrogate`` or a bare ``casadi.Function`` (``protocol.casadi_of``)."""
    f, bounds = casadi_of(law)
    if f.is_a("MXFunction"):
        f = f.expand()  # the network is assembled in SX
    bad = [f.name_in(i) for i in range(f.n_in()) if f.size_in(i) != (1, 1)]
    if bad:
        raise ConfigError(f"{where}: the bearing law's inputs must be scalars, {bad[0]!r} is not")
    return f, bounds

ELEMENTS = {c.kind: c for c in (Orifice, Pipe, Filter, CheckValve, ReliefValve, PressureControlValve,
                                CentrifugalPump, DisplacementPump, Cooler, TemperatureControlValve)}
BEARINGS = {"orifice": OrificeBearing, "surrogate": SurrogateBearing}
