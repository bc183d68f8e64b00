"""The thermal settings a case declares: the physics level, the ``[thermal]`` section, the pad
material and the journal's conduction path.

Plain frozen dataclasses with their ranges, apart from the solvers that use them
(``tehd``, ``pad_fem``, ``journal_heat``) so that reading a case, and solving an isothermal
one, does not load the thermal solver. SI units, temperatures in degC.
"""

from __future__ import annotations

from dataclasses import dataclass

from tpjb.errors import ConfigError
from tpjb.fullmodel.film.pivot import Pivot
from tpjb.schema import check_number

# shaft steel: the pads' default (PadMaterial below, 45 W/(m K)); the seed's rig rotor is
# 44.5 W/(m K) (seed Table 6.2)
STEEL_CONDUCTIVITY_W_MK = 45.0


@dataclass(frozen=True)
class JournalConduction:
    """``[thermal] journal = "conduction"``: the rotor fraction's heat path (SI).

    ``environment_distance_m``: d_A of seed eq 5.73; ``overhang_m``: the fraction's length
    beyond each side of the bearing; ``environment_C``: T_env, None for the supply
    temperature; ``shaft_h_W_m2K``: convection from the overhang's surface to T_env."""

    environment_distance_m: float
    overhang_m: float = 0.0
    conductivity_W_mK: float = STEEL_CONDUCTIVITY_W_MK
    environment_C: float | None = None
    shaft_h_W_m2K: float = 0.0

    def __post_init__(self):
        check_number(self.environment_distance_m, "JournalConduction.environment_distance_m", 0.0)
        check_number(self.overhang_m, "JournalConduction.overhang_m", 0.0, lo_ok=True)
        check_number(self.conductivity_W_mK, "JournalConduction.conductivity_W_mK", 0.0)
        check_number(self.shaft_h_W_m2K, "JournalConduction.shaft_h_W_m2K", 0.0, lo_ok=True)
        if self.environment_C is not None:
            check_number(self.environment_C, "JournalConduction.environment_C", -273.15)

    def environment(self, supply_C: float) -> float:
        """T_env [C]."""
        return float(supply_C if self.environment_C is None else self.environment_C)


@dataclass(frozen=True)
class PadMaterial:
    """Pad steel and its cooling (SI)."""

    youngs_modulus_Pa: float = 2.1e11
    poisson: float = 0.3
    expansion_1_K: float = 1.2e-5
    conductivity_W_mK: float = 45.0
    back_h_W_m2K: float = 50.0  # seed eq 5.52: faces other than film and pivot
    # heat capacity, only in a thermal transient: structural steel's density (EN 1993-1-1,
    # 3.2.6) and the rig steel's specific heat (seed Table 6.2, rotor: 475 J/(kg K))
    density_kg_m3: float = 7850.0
    specific_heat_J_kgK: float = 475.0

    def __post_init__(self):
        for name in ("youngs_modulus_Pa", "expansion_1_K", "conductivity_W_mK", "back_h_W_m2K",
                     "density_kg_m3", "specific_heat_J_kgK"):
            check_number(getattr(self, name), f"PadMaterial.{name}", 0.0)
        check_number(self.poisson, "PadMaterial.poisson", 0.0, 0.5)


PHYSICS = ("isothermal", "thd", "tehd")


@dataclass(frozen=True)
class ThermalSettings:
    """``[thermal]``: solid properties and the outer iteration. Steel by default."""

    reference_temperature_C: float = 20.0
    journal_temperature_C: float | None = None   # None: adiabatic journal (or conduction)
    journal_expansion_1_K: float = 1.2e-5
    housing_expansion_1_K: float = 1.2e-5
    pad: PadMaterial = PadMaterial()
    relaxation: float = 0.6
    tol_K: float = 1e-3
    tol_m: float = 1e-10
    max_iter: int = 80
    # the adiabatic journal's heat capacity in a thermal transient (``thermal_transient``):
    # the journal in the bearing width, steel (EN 1993-1-1 3.2.6; seed Table 6.2, rotor)
    journal_density_kg_m3: float = 7850.0
    journal_specific_heat_J_kgK: float = 475.0
    # the journal's heat path into the shaft (``journal_heat``); None: no path
    journal_conduction: JournalConduction | None = None
    # the temperature across the film: a parabola through the walls and the film mean
    # (``energy``), resolved on film_layers layers (``film_layers``) or on film_modes
    # polynomial modes (``film_modes``)
    film_profile: str = "parabolic"
    film_layers: int = 10
    film_modes: int = 7

    def __post_init__(self):
        if self.journal_conduction is not None and self.journal_temperature_C is not None:
            raise ConfigError("thermal.journal_temperature_C: not with journal = 'conduction' "
                              "(the conducting journal's temperature is solved for)")

    @property
    def journal(self) -> str:
        """``[thermal] journal``: "adiabatic", "fixed" or "conduction"."""
        if self.journal_conduction is not None:
            return "conduction"
        return "adiabatic" if self.journal_temperature_C is None else "fixed"


@dataclass(frozen=True)
class Physics:
    """What the static solve couples (see module docstring)."""

    physics: str = "isothermal"
    supply_temperature_C: float = 40.0
    thermal: ThermalSettings = ThermalSettings()
    pivot: Pivot = Pivot()

    @property
    def coupled(self) -> bool:
        return self.physics != "isothermal" or self.pivot.kind != "rigid"
