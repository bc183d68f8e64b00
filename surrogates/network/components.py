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
from tpjb.schema import Bool, Int, Map, Num, Str, param, table_of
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


# -- the ranges of the elements' keys ---------------------------------------------------------
DIAMETER = Num(gt=0.0, lt=1.0)        # a hole or a port [m]
CD = Num(ge=0.0, lt=1.0)              # a discharge coefficient
LEAK = Num(gt=0.0, lt=1.0)            # the area fraction a closed valve keeps
PRESSURE = Num(ge=0.0, lt=1e10)       # a gauge pressure [Pa] (below 100 kbar)
BAND = Num(gt=0.0, lt=1e10)           # a pressure band [Pa]
OIL_C = Num(gt=-50.0, lt=300.0)       # a temperature [degC], the lubricants' range
POSITIVE = Num(gt=0.0, lt=1e12)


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

    @classmethod
    def table(cls, extra=None):
        """The element's TOML table: its fields' keys (``param``) and ``extra`` keys."""
        return table_of(cls, extra)

    @classmethod
    def read(cls, t: dict, where: str, extra=None, **context):
        """The element of its checked table ``t`` (the ``extra`` keys checked, not kept)."""
        spec = cls.table(extra)
        return spec.build(cls, spec(t, where))

    def residuals(self, s: Port) -> list:
        raise NotImplementedError

    def outlet_temperatures(self, s: Port) -> list:
        return [s.T_from] * self.n_flows

    def outputs(self, s: Port) -> dict:
        return {}


@dataclass
class Orifice(Element):
    """Sharp-edged orifice(s): Q = n Cd (pi d^2 / 4) sqrt(2 dp / rho)."""

    diameter_m: float = param(spec=DIAMETER, doc="hole diameter [m]")
    Cd: float = param(0.61, CD, "discharge coefficient")
    n_holes: int = param(1, Int(ge=1, le=1000), "holes")
    kind = "orifice"

    def parameters(self):
        return {"diameter_m": self.diameter_m}

    def residuals(self, s):
        CdA = self.n_holes * self.Cd * circle_area(s.par["diameter_m"])
        return [(s.q[0] - orifice_flow(CdA, s.dp, s.rho)) / Q_SCALE]


@dataclass
class Pipe(Element):
    """Straight pipe: friction by Hagen-Poiseuille (laminar) and Blasius (turbulent) blended
    by the Reynolds number; the elevation head is in the driving pressure of every branch."""

    length_m: float = param(spec=Num(gt=0.0, lt=1e5), doc="length [m]")
    diameter_m: float = param(spec=Num(gt=0.0, lt=2.0), doc="inner diameter [m]")
    kind = "pipe"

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

    dp_rated_Pa: float = param(spec=BAND, doc="pressure drop at the rated flow [Pa]")
    rated_flow_l_min: float = param(spec=POSITIVE, doc="rated flow [l/min]")
    rated_temperature_C: float = param(40.0, OIL_C, "temperature of the rated point [degC]")
    clogging: float = param(1.0, Num(ge=1.0, lt=1000.0), "clogging factor (1: clean)")
    kind = "filter"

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

    diameter_m: float = param(spec=DIAMETER, doc="port diameter [m]")
    cracking_pressure_Pa: float = param(2e4, PRESSURE, "cracking pressure [Pa]")
    opening_band_Pa: float = param(5e4, BAND, "opening band above it [Pa]")
    Cd: float = param(0.61, CD, "discharge coefficient")
    leak_fraction: float = param(1e-6, LEAK, "area fraction of the closed valve")
    kind = "check_valve"

    def _opening(self, s):
        return clamp01((s.dp - self.cracking_pressure_Pa) / self.opening_band_Pa)


@dataclass
class ReliefValve(_OpeningValve):
    """Relief valve: opens proportionally from ``set_pressure_Pa`` (driving pressure) to full
    opening ``opening_band_Pa`` above it; orifice law through the open area."""

    diameter_m: float = param(spec=DIAMETER, doc="port diameter [m]")
    set_pressure_Pa: float = param(spec=BAND, doc="set pressure (driving pressure) [Pa]")
    opening_band_Pa: float = param(1e5, BAND, "full opening above it [Pa]")
    Cd: float = param(0.61, CD, "discharge coefficient")
    leak_fraction: float = param(1e-6, LEAK, "area fraction of the closed valve")
    kind = "relief_valve"

    def parameters(self):
        return {"set_pressure_Pa": self.set_pressure_Pa}

    def _opening(self, s):
        return clamp01((s.dp - s.par["set_pressure_Pa"]) / self.opening_band_Pa)



@dataclass
class PressureControlValve(Element):
    """Self-regulated pressure-reducing valve: the opening falls proportionally from full at
    ``setpoint - band`` to shut at ``setpoint`` of the downstream pressure, with a fixed
    bypass orifice in parallel (seed section 6.1)."""

    diameter_m: float = param(spec=DIAMETER, doc="port diameter [m]")
    setpoint_Pa: float = param(spec=BAND, doc="downstream pressure at which it shuts [Pa]")
    band_Pa: float = param(5e4, BAND, "proportional band below the setpoint [Pa]")
    Cd: float = param(0.61, CD, "discharge coefficient")
    bypass_diameter_m: float = param(0.0, Num(ge=0.0, lt=1.0), "fixed bypass orifice [m]")
    leak_fraction: float = param(1e-6, LEAK, "area fraction of the closed valve")
    kind = "pressure_control_valve"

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

    rated_speed_rpm: float = param(spec=Num(gt=0.0, le=1e6), doc="rated speed [rpm]")
    speed_rpm: float = param(None, Num(ge=0.0, le=1e6), "speed [rpm] (default: rated)")
    rundown_time_s: float = param(2.0, Num(gt=0.0, lt=1e6), "first-order rundown [s]")
    start_time_s: float = param(1.0, Num(gt=0.0, lt=1e6), "first-order start [s]")

    def __post_init__(self):
        if self.speed_rpm is None:
            self.speed_rpm = self.rated_speed_rpm

    def parameters(self):
        return {"speed_rpm": self.speed_rpm}

    def power_W(self, s):
        return -s.dp * s.q[0]  # hydraulic power: pressure rise (elevation included) times flow


@dataclass
class CentrifugalPump(Pump):
    """Centrifugal pump: head H = a0 s^2 + a1 Q s + a2 Q|Q| with s = speed / rated speed
    (affinity laws); the pressure rise is rho g H."""

    a0_m: float = param(0.0, Num(gt=0.0, lt=1e5), "shut-off head at the rated speed [m]",
                        required=True)
    a1_s_m2: float = param(0.0, Num(), "head term in Q s [s/m2]")
    a2_s2_m5: float = param(0.0, Num(lt=0.0), "head term in Q|Q| [s2/m5]", required=True)
    kind = "centrifugal_pump"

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

    rated_flow_l_min: float = param(0.0, POSITIVE, "flow at the rated speed [l/min]",
                                    required=True)
    slip_l_min: float = param(0.0, Num(ge=0.0, lt=1e12), "laminar slip at slip_pressure_Pa "
                              "[l/min]")
    slip_pressure_Pa: float = param(1e6, BAND, "[Pa]")
    rated_temperature_C: float = param(40.0, OIL_C, "temperature of the slip [degC]")
    kind = "displacement_pump"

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

    UA_W_K: float = param(spec=POSITIVE, doc="conductance times area [W/K]")
    water_flow_kg_s: float = param(spec=POSITIVE, doc="water flow [kg/s]")
    water_temperature_C: float = param(spec=OIL_C, doc="water inlet temperature [degC]")
    dp_rated_Pa: float = param(spec=PRESSURE, doc="oil pressure drop at the rated flow [Pa]")
    rated_flow_l_min: float = param(spec=POSITIVE, doc="[l/min]")
    water_cp_J_kgK: float = param(4180.0, Num(gt=0.0, lt=1e5), "[J/(kg K)]")
    kind = "cooler"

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

    cooler: Cooler = param(spec=Cooler.table(), doc="its cooler (a table)")
    port_diameter_m: float = param(spec=DIAMETER, doc="port diameter [m]")
    bypass_diameter_m: float = param(spec=DIAMETER, doc="bypass orifice [m]")
    setpoint_C: float = param(spec=OIL_C, doc="mixed temperature aimed at [degC]")
    # at least 1 mK: a narrower band (1e-300 K) overflows the valve's slope into LAPACK
    band_K: float = param(10.0, Num(ge=1e-3, lt=1e3), "proportional band [K]")
    Cd: float = param(0.61, CD, "discharge coefficient")
    leak_fraction: float = param(1e-3, LEAK, "area fraction of a closed port")
    kind = "temperature_control_valve"
    n_flows = 2
    flow_names = ("cooler", "bypass")

    def __post_init__(self):
        if isinstance(self.cooler, dict):  # as read
            self.cooler = Cooler.table().build(Cooler, self.cooler)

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

    speed_rpm: float = param(3000.0, Num(ge=0.0, le=1e6), "journal speed [rpm]")
    load_N: float = param(0.0, Num(ge=0.0, le=1e9), "load [N]")
    restrictor_diameter_m: float | None = param(None, DIAMETER, "supply restrictor orifice "
                                                "[m] (none: no restrictor)")
    restrictor_Cd: float = param(0.61, CD, "its discharge coefficient")
    min_flow_l_min: float = param(0.0, Num(ge=0.0, lt=1e12), "least supply flow [l/min]")
    max_pad_temperature_C: float | None = param(None, OIL_C, "limit [degC] (simulate, "
                                                "optimise)")
    min_film_thickness_m: float | None = param(None, Num(gt=0.0, lt=1e-2), "limit [m]")

    @property
    def n_internal(self):
        return 0 if self.restrictor_diameter_m is None else 1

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

    diameter_m: float = param(0.0, DIAMETER, "supply hole diameter [m]", required=True)
    n_holes: int = param(1, Int(ge=1, le=1000), "holes")
    Cd: float = param(0.61, CD, "discharge coefficient")
    kind = "orifice"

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
    min_pressure_Pa: float = param(1e3, Num(gt=0.0, lt=1e9), "the law's least supply "
                                   "pressure (smoothed below) [Pa]")
    bounds: dict | None = None   # training box {input: (low, high)} of a Surrogate (.npz, .json)
    case: str | None = None      # the full-model case of the bearing (verification of optima)
    kind = "surrogate"

    @classmethod
    def table(cls, extra=None):
        return table_of(cls, {"file": Str(), "allow_external_code": Bool(),
                              "fixed": Map(Num()), "case": Str(), **(extra or {})},
                        optional=("case",), defaults={"allow_external_code": False, "fixed": {}})

    @classmethod
    def read(cls, t: dict, where: str, extra=None, root="."):
        from pathlib import Path

        v = cls.table(extra)(t, where)
        path = Path(root) / v["file"]
        f, bounds = load_bearing_function(path, f"{where}.file", v["allow_external_code"])
        common = {k: v[k] for k in table_of(Bearing).fields}
        b = cls._checked(f, bounds, where, v["fixed"], path.name, file=str(path),
                         min_pressure_Pa=v["min_pressure_Pa"], **common)
        if "case" in v:
            case = Path(root) / v["case"]
            if not case.is_file():
                raise ConfigError(f"{where}.case: the full-model case file {case} does not exist")
            b.case = str(case)
        return b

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
