"""tpjb: tilting-pad journal bearings, from a validated full model to CasADi plant models.

Subpackages, each a layer on the ones before it:

- ``tpjb.fullmodel``: the reference bearing model (isothermal / THD / TEHD films, sumps,
  transients, FE rotor);
- ``tpjb.training``: parameter spaces, designs of experiments, the dataset store, runners;
- ``tpjb.rom``: POD bases, regressions and the reduced bearing;
- ``tpjb.surrogates``: heuristic laws, the lube-oil network and rotor plant models.

The names below are the short Python API; each is imported when first used, so that
``import tpjb`` (and the CLI) stays fast::

    case = tpjb.load_case("examples/test_rig_5pad_lop.toml")
    result = tpjb.solve(case)            # StaticResult, SI units
    result.stiffness_N_m                 # [[Kxx, Kxy], [Kyx, Kyy]]

SI units throughout; temperatures in degC.
"""

from importlib import import_module

__version__ = "0.2.0"

_LAZY = {
    "load_case": "tpjb.fullmodel.config",
    "make_case": "tpjb.fullmodel.config",
    "Case": "tpjb.fullmodel.config",
    "StaticResult": "tpjb.fullmodel.static",
    "solve_at_position": "tpjb.fullmodel.static",
    "ConfigError": "tpjb.errors",
    "ConvergenceError": "tpjb.errors",
    "load_space": "tpjb.training.space",
    "make_design": "tpjb.training.design",
    "run": "tpjb.training.runner",
    "Store": "tpjb.training.store",
    "ReducedBearing": "tpjb.rom.reduced",
    "BearingLaws": "tpjb.surrogates.laws",
    "load_network": "tpjb.surrogates.network.network",
    "examples": "tpjb.examples",
}

__all__ = ["__version__", "solve", *_LAZY]


def solve(case, progress=None):
    """Static equilibrium, performance and K, C of a bearing ``Case`` (``StaticResult``).

    The small banded and dense solves of the model run on one BLAS thread: more threads only
    oversubscribe the cores (see ``tpjb.threads``)."""
    from .fullmodel.static import solve_static
    from .threads import one_blas_thread

    with one_blas_thread():
        return solve_static(case, progress)


def __getattr__(name):
    if name in _LAZY:
        module = import_module(_LAZY[name])
        return module if name == "examples" else getattr(module, name)
    raise AttributeError(f"module 'tpjb' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
