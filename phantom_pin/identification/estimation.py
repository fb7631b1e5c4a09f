"""Estimation of the 14 base parameters (and of a richer friction) from sampled angles and torques: ``identify``.

The model is eq. (15) reduced to its base parameters (phantom_pin.base_parameters, docs/parameters.md):
tau = Y_b(theta, dtheta, ddtheta) beta, with beta the 8 dynamic combinations and the 6 friction values of
eq. (14), Y_b = base_regressor (the regressor of eq. (16), errata E3-E5), plus, for the friction models beyond
eq. (11), the columns of phantom_pin.identification.friction_models. The pipeline (docs/identification.md):

1. sampling: strictly increasing times, uniform (jitter up to 1 % of the step is resampled linearly onto a
   uniform grid; a gap of more than 1.5 steps is an error); several records (:func:`identify_records`) are
   filtered each on its own and their equations stacked;
2. velocities and accelerations: the angles (encoder-quantised, not assumed periodic) are low-pass filtered
   without phase (Butterworth, order 4, forward and backward) with the cut-off 10 x the data's bandwidth
   (phantom_pin.identification.filtering; the largest bandwidth of the records), then differentiated by central
   differences;
3. parallel filtering: every column of the regressor and the torques pass through the same zero-phase filter,
   so the torques and the regressor see the same filtering (filtering only one side would bias the fit, most of
   all near velocity reversals where the Coulomb column sgn(dtheta) jumps); then the ends (3 / cut-off
   seconds, twice) are dropped and the rows decimated to about twice the cut-off;
4. Coulomb's sign: the equation of joint i at a sample is dropped when |dtheta_i| falls below ``min_speed``
   anywhere within one cut-off period around it (the filter's reach): there the real friction (stiction,
   a smooth transition) is not a function of sgn(dtheta). ``torque_delay`` [s] aligns torques that act later
   than they are recorded (a controller with zero-order hold: h / 2). The set-up (phantom_pin.identification.
   payload): upside down, the gravity columns (pi11, pi12) change sign; a known payload's torque, filtered the
   same way, is subtracted from the torques;
5. least squares: ordinary (``method="ols"``) or weighted (``"wls"``, default: each joint's equations
   weighted by 1 / sigma_i, sigma_i the RMS of its OLS residual) or, with ``"consistent"``, the weighted fit
   constrained to physically consistent segment bodies (phantom_pin.identification.consistent). With
   ``friction_model="stribeck"`` or ``"stribeck-ripple"``, the Stribeck velocities and shape exponents are
   refined after the linear fit by variable projection (for given v_s, delta the rest is linear);
6. standard deviations: the sandwich H^-1 S H^-1 with H = G^T G (G the weighted Jacobian of the residuals) and
   S the Newey-West (1987) estimate of the scores' long-run covariance over the decimated time rows (Bartlett
   weights, ``hac_lags`` lags), which accounts for the correlation the filtering and any slow structure leave in
   the residuals; ``std_iid`` gives the textbook sigma^2 (A^T W^2 A)^-1 for comparison.

Diagnostics of the fit (residuals against the noise floor, against velocity and position, whiteness, the
excitation): phantom_pin.identification.diagnostics; validation (held-out records, k-fold in time):
phantom_pin.identification.validation.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from phantom_description.actuation import load_actuation
from phantom_description.device_data import DeviceData

from .equations import (
    MAX_SAMPLES,
    MIN_EQUATIONS_PER_PARAMETER,
    MIN_SAMPLES,
    SIGN_WINDOW_PERIODS,
    _equation_counts_ok,
    _fit,
    _prepare_records,
    _Record,
    default_lags,
    newey_west,
)
from .friction_models import DEFAULT_FRICTION_MODEL, RIPPLE_HARMONICS, check_friction_model
from .payload import Payload, check_mounting
from .result import (
    DEFAULT_MAX_CONDITION,
    DEFAULT_MAX_VIF,
    DEFAULT_MIN_SPEED,
    DEFAULT_PRECISE_RSD,
    METHODS,
    IdentificationResult,
    Residuals,
    _assemble,
    _model_columns,
    pi_from_base,
)

__all__ = ["IdentificationResult", "identify", "identify_records", "METHODS",
           "prediction_error", "FilteredData", "filtered_data", "Residuals", "residuals",
           "pi_from_base", "DEFAULT_MIN_SPEED", "DEFAULT_MAX_CONDITION", "DEFAULT_PRECISE_RSD", "DEFAULT_MAX_VIF",
           "MIN_SAMPLES", "MAX_SAMPLES", "MIN_EQUATIONS_PER_PARAMETER", "SIGN_WINDOW_PERIODS", "newey_west",
           "default_lags"]


def _check_options(method, friction_model, torque_delay, min_speed, max_condition, precise_rsd, max_vif,
                   mounting, payload, harmonics):
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    check_friction_model(friction_model)
    if isinstance(torque_delay, bool) or not (np.isfinite(float(torque_delay)) and abs(float(torque_delay)) < 1.0):
        raise ValueError(f"torque_delay must be a finite time [s] below 1 s, got {torque_delay!r}")
    for name, v in (("min_speed", min_speed), ("max_condition", max_condition), ("precise_rsd", precise_rsd),
                    ("max_vif", max_vif)):
        if isinstance(v, bool) or not (np.isfinite(float(v)) and float(v) >= 0):
            raise ValueError(f"{name} must be a non-negative finite number, got {v!r}")
    check_mounting(mounting)
    if payload is not None and not isinstance(payload, Payload):
        raise TypeError(f"payload must be a phantom_pin.identification.payload.Payload, got {type(payload).__name__}")
    if isinstance(harmonics, bool) or not isinstance(harmonics, int) or not 1 <= harmonics <= 8:
        raise ValueError(f"harmonics must be an integer in [1, 8], got {harmonics!r}")


def identify_records(records, *, method: str = "wls", friction_model: str = DEFAULT_FRICTION_MODEL,
                     cutoff: float | None = None, min_speed: float = DEFAULT_MIN_SPEED,
                     max_condition: float = DEFAULT_MAX_CONDITION, precise_rsd: float = DEFAULT_PRECISE_RSD,
                     max_vif: float = DEFAULT_MAX_VIF, torque_delay: float = 0.0, pi_reference=None,
                     data: DeviceData | None = None, length_set: str = "default", mounting: str = "upright",
                     payload: Payload | None = None, harmonics: int = RIPPLE_HARMONICS, hac_lags: int | None = None,
                     held_out=None, folds: int = 0, diagnostics: bool = True) -> IdentificationResult:
    """Identify one device from several records fitted together: ``records`` a list of (times (n,) [s],
    theta (n, 3) [rad], tau (n, 3) [N m]) triples (each filtered on its own, one cut-off; the equations stacked).

    ``theta`` are the paper's angles (theta3 absolute, docs/conventions.md), as measured (quantised); ``tau`` the
    joint torques on theta (motor torque x transmission ratio). Pipeline and options: module docstring.
    ``friction_model``: "coulomb-viscous" (eq. 11, default), "stribeck" or "stribeck-ripple"
    (phantom_pin.identification.friction_models; ``harmonics`` of the ripple). ``cutoff`` [Hz] overrides the
    data-driven cut-off; ``min_speed`` [rad/s] (0.2) drops the equations near zero speed; ``torque_delay`` [s]
    is how much later the torques act than they are logged (half a sample period for a loop with zero-order
    hold); ``mounting`` ("upright" or "upside-down") and ``payload`` (a known payload.Payload at the tool) describe
    the set-up, the result being the bare arm's; ``pi_reference`` (18,) gives the unidentifiable part of
    ``result.pi`` (default Table 2); ``data``/``length_set`` (the segment geometry, the prior bodies, the
    transmission ratios of the ripple, the lengths of the payload's lever) default to the packaged data file.
    ``hac_lags``: Newey-West lags (default: the rule of :func:`default_lags`).

    Validation (phantom_pin.identification.validation): ``held_out`` a list of records predicted, never fitted;
    ``folds`` >= 2: k-fold cross-validation in time over the fitted records. ``diagnostics``: analyse the
    residuals (phantom_pin.identification.diagnostics) and warn with ModelMismatchWarning where they show
    structure the model cannot explain.

    Raises :class:`IdentificationDataError` for malformed data (missing or misshapen arrays, NaN, times not
    strictly increasing or not uniform, too short) and :class:`IdentificationError` for data too poorly
    excited to identify (no motion, condition number above ``max_condition``, or too few equations).
    """
    _check_options(method, friction_model, torque_delay, min_speed, max_condition, precise_rsd, max_vif,
                   mounting, payload, harmonics)
    if hac_lags is not None and (isinstance(hac_lags, bool) or not isinstance(hac_lags, int) or hac_lags < 0):
        raise ValueError(f"hac_lags must be a non-negative integer or None, got {hac_lags!r}")
    if isinstance(folds, bool) or not isinstance(folds, int) or folds < 0 or folds == 1:
        raise ValueError(f"folds must be 0 (no cross-validation) or an integer >= 2, got {folds!r}")
    recs = _prepare_records(records, cutoff, min_speed, torque_delay, mounting, payload, data, length_set)
    _equation_counts_ok(recs, min_speed)
    ratio = np.asarray(load_actuation(data).ratio, dtype=float)
    fit = _fit(recs, friction_model, method, ratio, harmonics, hac_lags)
    options = {"mounting": mounting, "payload": payload, "min_speed": float(min_speed),
               "torque_delay": float(torque_delay)}
    result = _assemble(recs, fit, friction_model, method, ratio, harmonics, pi_reference, data, length_set,
                       precise_rsd, max_vif, max_condition, options)
    if diagnostics:
        from .diagnostics import analyse, warn_mismatch

        diag = analyse(result, recs, fit, ratio)
        result = dataclasses.replace(result, diagnostics=diag)
        warn_mismatch(diag, stacklevel=3)
    if held_out is not None or folds:
        from .validation import validate

        result = dataclasses.replace(result, validation=validate(
            result, recs, fit, held_out=held_out, folds=folds, ratio=ratio, harmonics=harmonics,
            settings=dict(min_speed=min_speed, torque_delay=torque_delay, mounting=mounting, payload=payload,
                          data=data, length_set=length_set)))
    return result


def identify(times, theta, tau, *, method: str = "wls", friction_model: str = DEFAULT_FRICTION_MODEL,
             cutoff: float | None = None, min_speed: float = DEFAULT_MIN_SPEED,
             max_condition: float = DEFAULT_MAX_CONDITION, precise_rsd: float = DEFAULT_PRECISE_RSD,
             max_vif: float = DEFAULT_MAX_VIF, torque_delay: float = 0.0, pi_reference=None,
             data: DeviceData | None = None, length_set: str = "default", mounting: str = "upright",
             payload: Payload | None = None, harmonics: int = RIPPLE_HARMONICS, hac_lags: int | None = None,
             held_out=None, folds: int = 0, diagnostics: bool = True) -> IdentificationResult:
    """Identify the 14 base parameters (and the friction model's) from one record: sampled ``times`` (n,) [s],
    ``theta`` (n, 3) [rad], ``tau`` (n, 3) [N m]. :func:`identify_records` with one record; options there.
    Equations of eq. (15)-(16) in the base parameters; the numbers measured on a known truth:
    docs/identification.md."""
    return identify_records([(times, theta, tau)], method=method, friction_model=friction_model, cutoff=cutoff,
                            min_speed=min_speed, max_condition=max_condition, precise_rsd=precise_rsd,
                            max_vif=max_vif, torque_delay=torque_delay, pi_reference=pi_reference, data=data,
                            length_set=length_set, mounting=mounting, payload=payload, harmonics=harmonics,
                            hac_lags=hac_lags, held_out=held_out, folds=folds, diagnostics=diagnostics)


@dataclass(frozen=True)
class FilteredData:
    """The data as the fit sees them (steps 1-4 of the module docstring), on the decimated rows.

    ``times`` (m,) [s]; ``regressor`` (m, 3, 14): the parallel-filtered base regressor (gravity columns turned
    with the mounting); ``tau`` (m, 3) [N m]: the filtered (and delay-aligned) torques, less a payload's;
    ``keep`` (m, 3) bool: the joint equations used (speed at least ``min_speed``); ``bandwidth``, ``cutoff``
    [Hz]; ``rate`` [Hz] of the decimated rows; ``dtheta`` (m, 3) [rad/s] and ``theta`` (m, 3) [rad]: the filtered
    velocity and angle at those rows (for the residuals' structure).
    """

    times: np.ndarray
    regressor: np.ndarray
    tau: np.ndarray
    keep: np.ndarray
    bandwidth: float
    cutoff: float
    rate: float
    dtheta: np.ndarray | None = None
    theta: np.ndarray | None = None


def _filtered_view(rec: _Record) -> FilteredData:
    return FilteredData(rec.times, rec.Yf, rec.tf, rec.keep, rec.band, rec.cutoff, rec.rate / rec.step,
                        rec.dth[rec.idx], rec.thf[rec.idx])


def filtered_data(times, theta, tau, *, cutoff: float | None = None, min_speed: float = DEFAULT_MIN_SPEED,
                  torque_delay: float = 0.0, mounting: str = "upright", payload: Payload | None = None,
                  data: DeviceData | None = None, length_set: str = "default") -> FilteredData:
    """The filtered, decimated equations of :func:`identify` for these data (same checks, same errors)."""
    check_mounting(mounting)
    recs = _prepare_records([(times, theta, tau)], cutoff, min_speed, torque_delay, mounting, payload, data,
                            length_set)
    return _filtered_view(recs[0])


def _errors(e: np.ndarray, tf: np.ndarray, keep: np.ndarray) -> dict:
    e, tf = e * keep, tf * keep
    return {"relative_rms": float(np.linalg.norm(e) / np.linalg.norm(tf)),
            "relative_rms_joint": np.linalg.norm(e, axis=0) / np.linalg.norm(tf, axis=0),
            "rms": np.sqrt(np.sum(e**2, axis=0) / np.maximum(np.sum(keep, axis=0), 1))}


def prediction_error(result: IdentificationResult, times, theta, tau, *, torque_delay: float | None = None,
                     min_speed: float = 0.0) -> dict:
    """How well ``result`` predicts the torques of other data (a held-out motion), through the same pipeline.

    The data are filtered as in :func:`identify` (``result.cutoff``, the same mounting and payload), the
    predicted torque is the filtered regressor of the result's friction model times its parameters (= the
    parallel-filtered ``result.predict`` along the data), compared with the filtered measured torques at every
    decimated sample (with ``min_speed`` > 0 only where the joint is faster than that, as in the fit: through a
    velocity reversal the model's sgn(dtheta) differs from any real friction). ``torque_delay`` defaults to the
    fit's. Returns ``{"relative_rms": ||e|| / ||tau|| over all joints, "relative_rms_joint": (3,), "rms": (3,)
    [N m]}``.
    """
    delay = result.torque_delay if torque_delay is None else torque_delay
    recs = _prepare_records([(times, theta, tau)], result.cutoff, min_speed, delay, result.mounting,
                            result.payload, None, "default")
    rec = recs[0]
    X, x = _model_columns(result, rec)
    return _errors(X @ x - rec.tf, rec.tf, rec.keep)


def residuals(result: IdentificationResult, times, theta, tau) -> Residuals:
    """:class:`Residuals` of ``result`` on a record (fitted or held out), through the fit's pipeline (its cut-off,
    ``min_speed``, torque delay, mounting and payload) and its friction model."""
    rec = _prepare_records([(times, theta, tau)], result.cutoff, result.min_speed, result.torque_delay,
                           result.mounting, result.payload, None, "default")[0]
    X, x = _model_columns(result, rec)
    return Residuals(rec.times, rec.thf[rec.idx], rec.dth[rec.idx], rec.tf, X @ x, rec.keep)
