"""The result of an identification: :class:`IdentificationResult`, assembled from a fit (``_assemble``: the base
parameters, pi, the friction model's named extra parameters, the excitation and precision flags, the physically
consistent bodies), and what it predicts on a record (``_model_columns``, :class:`Residuals`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from phantom_description.device_data import load_device_data
from phantom_description.inertia import Body

from ..base_parameters import BASE_MATRIX, BASE_NAMES, base_parameters
from ..closed_form import PI, _pi, regressor
from ..errors import IdentificationError
from .equations import _Fit, _joint_rms, _Record, _scaled_condition, variance_inflation
from .friction_models import DEFAULT_FRICTION_MODEL, ripple_torque, stribeck_curve
from .payload import Payload

__all__ = ["IdentificationResult", "Residuals", "pi_from_base", "METHODS", "DEFAULT_MIN_SPEED",
           "DEFAULT_MAX_CONDITION", "DEFAULT_PRECISE_RSD", "DEFAULT_MAX_VIF"]

METHODS = ("wls", "ols", "consistent")
#: Default speed [rad/s] below which a joint's equation is dropped (Coulomb sign unreliable): 4 x the smooth
#: friction's velocity scale of the simulator (tanh(4) = 0.9993), and well above the velocity noise of a
#: filtered quadrature encoder (about 1e-3 rad/s at a 10 Hz cut-off).
DEFAULT_MIN_SPEED = 0.2
#: Data whose column-scaled base regressor has a larger condition number are too poorly excited.
DEFAULT_MAX_CONDITION = 1e3
#: A parameter is "precise" if its relative standard deviation is below this (0.2 %): an error of 1 % is then
#: 5 standard deviations away. A property of the noise and the record's length, not of the excitation.
DEFAULT_PRECISE_RSD = 2e-3
#: A parameter is "well excited" if its variance inflation factor 1 / (1 - R_k^2) is at most this: its regressor
#: column is not nearly a combination of the others, so its uncertainty is set by the noise and shrinks with a
#: longer record. 10 is the textbook threshold of collinearity (e.g. Kutner et al., Applied Linear Statistical
#: Models, sec. 10.5); the data of the designed excitation reach about 7 (pi18; docs/identification.md).
DEFAULT_MAX_VIF = 10.0


def pi_from_base(beta, pi_reference=PI) -> np.ndarray:
    """The pi (18,) with base parameters ``beta`` (14,) whose unidentifiable part is that of ``pi_reference``.

    pi = pi_ref + K^+ (beta - K pi_ref), K = BASE_MATRIX: the component of pi in the null space of K (the four
    column relations of docs/parameters.md) is pi_ref's, so K pi = beta exactly and Y pi = Y_b beta.
    """
    beta = np.asarray(beta, dtype=float)
    ref = _pi(pi_reference)
    return ref + np.linalg.pinv(BASE_MATRIX) @ (beta - BASE_MATRIX @ ref)


@dataclass(frozen=True)
class IdentificationResult:
    """What :func:`identify` found. Arrays in BASE_NAMES order (SI) unless stated.

    ``base`` (14,) beta and ``std`` (14,) standard deviations (Newey-West, module docstring; ``std_iid`` the
    white-residual ones); ``rsd`` = std / |base|; ``precise`` (14,) rsd below ``DEFAULT_PRECISE_RSD``;
    ``well_excited`` (14,) variance inflation factor ``vif`` at most ``DEFAULT_MAX_VIF``; ``pi`` (18,) in the
    paper's order reproducing the fit (``pi_note`` says where its unidentifiable part comes from); ``covariance``
    (14, 14); ``residual_rms`` (3,) [N m] per joint, ``relative_residual`` = ||r|| / ||tau|| over the fitted
    (filtered) equations; ``condition_number`` of the column-scaled regressor of the data; ``bandwidth``,
    ``cutoff``, ``rate`` [Hz]; ``n_equations`` used and ``excluded_fraction`` (near-zero speed); ``method``;
    ``bodies`` (consistent fit only, segment name -> phantom_description.inertia.Body, every one checked).

    Friction beyond eq. (11) (``friction_model``; phantom_pin.identification.friction_models), None for
    "coulomb-viscous": ``breakaway`` (3,) [N m] F_s, ``stribeck_velocity`` (3,) [rad/s], ``stribeck_shape``
    (3,) delta; ``ripple_cos``, ``ripple_sin`` (3, H) [N m] ("stribeck-ripple"); ``friction_std`` their
    standard deviations by the same names. pi13..pi15 are then the sliding (Coulomb) levels F_c.

    ``mounting``, ``payload``: the set-up the data were taken in (the parameters are the bare arm's, upright);
    ``n_records``; ``diagnostics`` (phantom_pin.identification.diagnostics.Diagnostics); ``validation``
    (held-out and k-fold errors, phantom_pin.identification.validation), or None.
    """

    base: np.ndarray
    std: np.ndarray
    well_excited: np.ndarray
    pi: np.ndarray
    pi_note: str
    covariance: np.ndarray
    residual_rms: np.ndarray
    relative_residual: float
    condition_number: float
    bandwidth: float
    cutoff: float
    rate: float
    n_equations: int
    excluded_fraction: float
    method: str
    weights: np.ndarray
    bodies: dict[str, Body] | None = None
    names: tuple[str, ...] = field(default=BASE_NAMES)
    precise: np.ndarray | None = None
    vif: np.ndarray | None = None
    std_iid: np.ndarray | None = None
    friction_model: str = DEFAULT_FRICTION_MODEL
    breakaway: np.ndarray | None = None
    stribeck_velocity: np.ndarray | None = None
    stribeck_shape: np.ndarray | None = None
    ripple_cos: np.ndarray | None = None
    ripple_sin: np.ndarray | None = None
    friction_std: dict = field(default_factory=dict)
    ratio: np.ndarray | None = None
    mounting: str = "upright"
    payload: Payload | None = None
    n_records: int = 1
    min_speed: float = DEFAULT_MIN_SPEED
    torque_delay: float = 0.0
    hac_lags: int = 0
    diagnostics: object | None = None
    validation: dict | None = None

    @property
    def rsd(self) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return self.std / np.abs(self.base)

    @property
    def coulomb(self) -> np.ndarray:
        return self.base[8:11]

    @property
    def viscous(self) -> np.ndarray:
        return self.base[11:14]

    def friction_torque(self, theta, dtheta) -> np.ndarray:
        """The identified friction (..., 3) [N m] beyond the rigid body: eq. (11) with sgn, plus the Stribeck
        excess and the ripple of the friction model."""
        theta, dtheta = np.asarray(theta, dtype=float), np.asarray(dtheta, dtype=float)
        tau = self.coulomb * np.sign(dtheta) + self.viscous * dtheta
        if self.breakaway is not None:
            tau = tau + (self.breakaway - self.coulomb) * np.sign(dtheta) * stribeck_curve(
                dtheta, self.stribeck_velocity, self.stribeck_shape)
        if self.ripple_cos is not None:
            tau = tau + ripple_torque(theta, self.ratio, self.ripple_cos, self.ripple_sin)
        return tau

    def predict(self, theta, dtheta, ddtheta) -> np.ndarray:
        """Joint torques (..., 3) [N m] of the identified model of the bare arm, upright: eq. (15), regressor(...)
        @ pi (sgn friction), plus the friction model's extra terms."""
        tau = regressor(theta, dtheta, ddtheta) @ self.pi
        if self.friction_model != "coulomb-viscous":
            theta, dtheta = np.asarray(theta, dtype=float), np.asarray(dtheta, dtype=float)
            tau = tau - (self.coulomb * np.sign(dtheta) + self.viscous * dtheta) + self.friction_torque(theta, dtheta)
        return tau

    def table(self) -> str:
        """Plain-text table: name, estimate, standard deviation, relative sd, precise, well excited, and the
        extra friction parameters."""
        precise = self.precise if self.precise is not None else np.zeros(14, bool)
        lines = [f"{'name':8s} {'estimate':>13s} {'std':>11s} {'rsd %':>8s}  precise  well excited (VIF)"]
        for k, name in enumerate(self.names):
            vif = "" if self.vif is None else f" ({self.vif[k]:.2f})"
            lines.append(f"{name:8s} {self.base[k]:13.6e} {self.std[k]:11.3e} {100 * self.rsd[k]:8.3f}  "
                         f"{'yes' if precise[k] else 'no ':7s}  {'yes' if self.well_excited[k] else 'no'}{vif}")
        for name in ("breakaway", "stribeck_velocity", "stribeck_shape"):
            v = getattr(self, name)
            if v is not None:
                s = self.friction_std.get(name, np.full(3, np.nan))
                lines.append(f"{name:18s} " + "  ".join(f"{a:.5g} +- {b:.2g}" for a, b in zip(v, s)))
        if self.ripple_cos is not None:
            amp = np.hypot(self.ripple_cos, self.ripple_sin)
            lines.append("ripple amplitude [N m], harmonics 1.." + str(amp.shape[1]) + " of the motor angle: "
                         + "; ".join(" ".join(f"{a:.3g}" for a in row) for row in amp))
        return "\n".join(lines)


# --- the records ----------------------------------------------------------------------------------------------


def _assemble(recs: list[_Record], fit: _Fit, model: str, method: str, ratio, harmonics: int,
              pi_reference, data, length_set, precise_rsd: float, max_vif: float, max_condition: float,
              options: dict) -> IdentificationResult:
    sys = fit.sys
    n_eq = sys.y.size
    total = sum(rec.keep.size for rec in recs)
    A14 = sys.A[:, :14]
    cond, worst = _scaled_condition(A14)
    if not cond <= max_condition:
        k = int(np.argmax(np.abs(worst)))
        raise IdentificationError(
            f"too poorly excited: the column-scaled base regressor of the data has condition number {cond:.3g} "
            f"(at most {max_condition:g} allowed); least determined: {BASE_NAMES[k]} (weight {abs(worst[k]):.2f} "
            "in the weakest direction). Use an excitation (phantom_pin.identification.design_excitation)")
    beta = fit.x[:14].copy()
    cov = fit.cov_full[:14, :14]
    ref = _pi(PI if pi_reference is None else pi_reference)
    note = "unidentifiable part (the null space of BASE_MATRIX) taken from " + (
        "Table 2" if pi_reference is None else "pi_reference")
    pi = pi_from_base(beta, ref)
    x = fit.x.copy()
    bodies = None
    if method == "consistent":
        from phantom_description.inertia import pi_segments

        from .consistent import fit_consistent

        data = data or load_device_data()
        # the metric: the white-residual information of the 14 base parameters, formed directly (the inverse of
        # an inverted covariance loses digits: the unscaled matrix spans many decades, and the bounded solve then
        # stalls at its evaluation cap), the extra friction parameters eliminated (Schur complement)
        I = fit.info_iid
        info = I[:14, :14] - (I[:14, 14:] @ np.linalg.solve(I[14:, 14:], I[14:, :14]) if I.shape[0] > 14 else 0.0)
        bodies, friction = fit_consistent(beta, info, data, length_set)
        pi = np.concatenate([pi_segments(bodies, data.lengths(length_set), data.g), friction])
        new = base_parameters(pi)
        if x.size > 14:  # the extras follow the base parameters along their regression on them
            C = fit.cov_full
            x[14:] += C[14:x.size, :14] @ np.linalg.solve(C[:14, :14], new - beta)
        beta = new
        x[:14] = beta
        note = "eq. (10) of the physically consistent bodies (closest to the prior in the family that fits)"
    r_all = sys.y - sys.A @ x
    rms = _joint_rms(r_all, sys.joint)
    std = np.sqrt(np.diag(cov))
    std_iid = np.sqrt(np.diag(fit.cov_iid))[:14]
    vif = variance_inflation(A14 * fit.w[sys.joint][:, None])
    with np.errstate(divide="ignore", invalid="ignore"):
        precise = std / np.abs(beta) < precise_rsd
    extras: dict = {}
    fstd: dict = {}
    if model != "coulomb-viscous":
        sd = np.sqrt(np.diag(fit.cov_full))
        p = x.size
        extras["breakaway"] = beta[8:11] + x[14:17]
        # var(F_c + dF) = var(F_c) + var(dF) + 2 cov
        C = fit.cov_full
        fstd["breakaway"] = np.sqrt(np.array([C[8 + i, 8 + i] + C[14 + i, 14 + i] + 2 * C[8 + i, 14 + i]
                                              for i in range(3)]))
        extras["stribeck_velocity"] = np.exp(fit.z[:3])
        extras["stribeck_shape"] = np.exp(fit.z[3:])
        fstd["stribeck_velocity"] = sd[p:p + 3]
        fstd["stribeck_shape"] = sd[p + 3:p + 6]
        fstd["stribeck_excess"] = sd[14:17]
        if model == "stribeck-ripple":
            c = x[17:].reshape(3, harmonics, 2)
            s = sd[17:p].reshape(3, harmonics, 2)
            extras["ripple_cos"], extras["ripple_sin"] = c[..., 0].copy(), c[..., 1].copy()
            fstd["ripple_cos"], fstd["ripple_sin"] = s[..., 0].copy(), s[..., 1].copy()
    return IdentificationResult(
        base=beta, std=std, well_excited=vif <= max_vif, pi=pi, pi_note=note, covariance=cov, residual_rms=rms,
        relative_residual=float(np.linalg.norm(r_all) / np.linalg.norm(sys.y)), condition_number=cond,
        bandwidth=max(rec.band for rec in recs), cutoff=recs[0].cutoff, rate=recs[0].rate, n_equations=n_eq,
        excluded_fraction=float(1.0 - n_eq / total), method=method, weights=fit.w, bodies=bodies, precise=precise,
        vif=vif, std_iid=std_iid, friction_model=model, friction_std=fstd,
        ratio=None if model != "stribeck-ripple" else np.asarray(ratio, dtype=float), n_records=len(recs),
        hac_lags=fit.lags, **extras, **options)


def _model_columns(result: IdentificationResult, rec: _Record) -> np.ndarray:
    """The filtered regressor of ``result``'s friction model on ``rec`` (m, 3, p) and the parameter vector (p,)."""
    model = result.friction_model
    if model == "coulomb-viscous":
        return rec.Yf, result.base
    H = 0 if result.ripple_cos is None else result.ripple_cos.shape[1]
    ratio = result.ratio if result.ratio is not None else np.ones(3)
    X = rec.columns(model, result.stribeck_velocity, result.stribeck_shape, ratio, max(H, 1))
    x = [result.base, result.breakaway - result.coulomb]
    if model == "stribeck-ripple":
        x.append(np.stack([result.ripple_cos, result.ripple_sin], axis=-1).reshape(-1))
    return X, np.concatenate(x)


@dataclass(frozen=True)
class Residuals:
    """The identified model against one record, as the fit sees it (filtered, decimated rows): ``times`` (m,) [s],
    ``theta``, ``dtheta`` (m, 3) the filtered angles and speeds, ``measured`` and ``predicted`` (m, 3) [N m] the
    filtered torques, ``keep`` (m, 3) the equations faster than the fit's ``min_speed``; ``residual`` (m, 3)
    measured - predicted where kept, NaN elsewhere."""

    times: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray
    keep: np.ndarray

    @property
    def residual(self) -> np.ndarray:
        return np.where(self.keep, self.measured - self.predicted, np.nan)
