"""95 % prediction intervals of a calibrated supply (``tpjb calibrate`` / ``validate flow-rates``).

The relative variance of a row's predicted flow is the parameters' part and a model
discrepancy::

    v = g C g^T + delta^2,   half-width (relative) = z sqrt(v),   z = 1.96

``g`` the relative flow sensitivity ``dQ/dtheta / Q`` at the row (the implicit-function
derivative of ``calibration.RowModel``), ``C`` the Gauss-Newton covariance of the calibrated
parameters, ``delta`` the discrepancy: what the model misses at rows it was not fitted on,
estimated from the leave-one-out errors ``e_i = Q_measured / Q_left_out - 1`` as
``delta^2 = max(s^2 - mean(g C g^T), 0)`` (the leave-one-out errors already hold the
parameters' part), with the scale ``s`` of one of two estimators:

* ``normal``: ``s^2 = mean(e_i^2)``, the Gaussian maximum-likelihood scale about zero;
* ``mad``: ``s = 1.4826 median |e_i|``, the median absolute deviation about zero, which
  equals the normal's for Gaussian errors and is not inflated by a row the model cannot
  reach (breakdown point 50 %, but only 37 % efficient at the normal);
* ``huber``: Huber's proposal 2 scale about zero (Huber 1981, Robust Statistics, section
  5.6; c = 1.5, the default of R's ``MASS::hubers``): ``mean(psi_c(e_i / s)^2) = beta(c)``,
  ``psi_c`` the clip to [-c, c], ``beta`` its normal expectation so that ``s`` is the
  normal's standard deviation for Gaussian errors; a row farther out than c s counts as at c s.

Which one is judged leave-one-out, without the rows' own errors: row i's interval is centred
on its leave-one-out prediction with the discrepancy of the other rows' errors, and the mean
interval score of Gneiting & Raftery (2007, J. Am. Stat. Assoc. 102, 359-378, eq. 43) at
alpha = 0.05, ``(u - l) + (2 / alpha) (distance of the measurement outside [l, u])``, a proper
score of the interval, chooses the estimator (the smaller). The coverage and mean half-width
of those leave-one-out intervals are what the calibration reports.

``[calibration]`` of a calibrated case (written by ``tpjb calibrate``) carries ``parameters``
(names), ``covariance`` (physical units), ``discrepancy`` (the estimator) and
``discrepancy_rel_std``; ``calibration.predict_intervals`` evaluates them at any rows.
"""

from __future__ import annotations

import math

import numpy as np

from tpjb.errors import ConfigError

Z95 = 1.959963984540054  # two-sided 95 % quantile of the normal distribution
ALPHA = 0.05
MAD_NORMAL = 1.482602218505602  # 1 / Phi^-1(3/4): the MAD's consistency factor for a normal
METHODS = ("normal", "mad", "huber")
HUBER_C = 1.5


def huber_scale(e, c: float = HUBER_C) -> float:
    """Huber's proposal 2 scale of ``e`` about zero (fixed point from the MAD's start)."""
    from scipy.stats import norm

    e = np.abs(np.asarray(e, float))
    beta = 2 * norm.cdf(c) - 1 - 2 * c * norm.pdf(c) + 2 * c * c * norm.sf(c)
    s = MAD_NORMAL * float(np.median(e)) or float(np.sqrt(np.mean(e * e)))
    for _ in range(500):
        if s == 0.0:
            return 0.0
        new = math.sqrt(float(np.mean(np.minimum(e, c * s) ** 2)) / beta)
        if abs(new - s) <= 1e-12 * s:
            return new
        s = new
    return s


def scale(e, method: str) -> float:
    e = np.abs(np.asarray(e, float))
    if method == "normal":
        return float(np.sqrt(np.mean(e * e)))
    if method == "mad":
        return float(MAD_NORMAL * np.median(e))
    if method == "huber":
        return huber_scale(e)
    raise ConfigError(f"discrepancy: must be one of {', '.join(METHODS)}, got {method!r}")


def discrepancy(e, v_param, method: str) -> float:
    """Relative discrepancy std from the leave-one-out errors ``e`` and the parameters'
    relative variances ``v_param`` at the same rows."""
    return math.sqrt(max(scale(e, method) ** 2 - float(np.mean(v_param)), 0.0))


def loo_intervals(e, v_param, method: str) -> dict:
    """Leave-one-out 95 % intervals: row i's relative half-width from ``v_param[i]`` and the
    discrepancy of the other rows' errors; coverage, mean half-width, mean interval score
    (all relative to the prediction)."""
    e, v = np.asarray(e, float), np.asarray(v_param, float)
    n = e.size
    hw = np.empty(n)
    for i in range(n):
        d = discrepancy(np.delete(e, i), np.delete(v, i), method)
        hw[i] = Z95 * math.sqrt(v[i] + d * d)
    out = np.maximum(np.abs(e) - hw, 0.0)
    return {"method": method, "half_width": hw.tolist(), "inside": (out == 0).tolist(),
            "n_inside": int((out == 0).sum()), "mean_half_width": float(hw.mean()),
            "interval_score": float(np.mean(2 * hw + 2 / ALPHA * out))}


def choose_discrepancy(e, v_param) -> tuple[dict, dict]:
    """Both estimators' leave-one-out intervals and the one with the lower interval score."""
    got = {m: loo_intervals(e, v_param, m) for m in METHODS}
    return got, min(got.values(), key=lambda g: (g["interval_score"], g["method"]))


def read_calibration(case: dict) -> dict | None:
    """The ``[calibration]`` table of a case, checked; None without one."""
    t = case.get("calibration")
    if t is None:
        return None
    names = t.get("parameters")
    cov = t.get("covariance")
    if (not isinstance(names, list) or not all(isinstance(k, str) for k in names)
            or not isinstance(cov, list) or len(cov) != len(names)
            or any(not isinstance(r, list) or len(r) != len(names) for r in cov)):
        raise ConfigError("calibration: needs parameters (names) and covariance (a square "
                          "matrix of their size), as tpjb calibrate writes them")
    C = np.array(cov, float)
    if not np.all(np.isfinite(C)) or np.any(np.linalg.eigvalsh(0.5 * (C + C.T)) < -1e-12 * max(
            np.abs(C).max(), 1e-300)):
        raise ConfigError("calibration.covariance: must be finite and positive semi-definite")
    missing = [k for k in names if k not in case.get("supply", {})]
    if missing:
        raise ConfigError(f"calibration.parameters: {', '.join(missing)} not in [supply]")
    method = t.get("discrepancy", "normal")
    if method not in METHODS:
        raise ConfigError(f"calibration.discrepancy: must be one of {', '.join(METHODS)}, "
                          f"got {method!r}")
    d = t.get("discrepancy_rel_std")
    if not isinstance(d, (int, float)) or isinstance(d, bool) or not (0 <= d < 1):
        raise ConfigError(f"calibration.discrepancy_rel_std: must be a number in [0, 1), got {d!r}")
    return {"parameters": tuple(names), "covariance": C, "discrepancy": method,
            "discrepancy_rel_std": float(d)}
