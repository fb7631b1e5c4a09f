"""The equations of the identification and the fit behind them (phantom_pin.identification.estimation's engine).

Per record (:func:`_prepare_records`): the checks and the uniform grid, the zero-phase filtering of the angles and
their derivatives, the parallel-filtered base regressor (gravity columns turned with the mounting) and torques
(delay-aligned, less a known payload's), the equations kept away from zero speed, the decimated rows. Then the
stacked system of a friction model (:func:`_system`), weighted least squares, the nonlinear refinement of the
Stribeck curve (:func:`_nonlinear`) and the Newey-West sandwich covariance (:func:`newey_west`, :func:`_sandwich`).
The steps and their reasons: estimation's module docstring and docs/identification.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from phantom_description.device_data import DeviceData, load_device_data

from ..base_parameters import base_regressor
from ..errors import IdentificationDataError, IdentificationError
from . import filtering
from .friction_models import SHAPE_BOUNDS, VELOCITY_BOUNDS, extra_columns, n_extra
from .payload import Payload, gravity_sign

__all__ = ["MIN_SAMPLES", "MAX_SAMPLES", "MIN_EQUATIONS_PER_PARAMETER", "SIGN_WINDOW_PERIODS", "newey_west",
           "default_lags", "variance_inflation"]

#: Fewest samples of a record (before anything else is checked).
MIN_SAMPLES = 500
#: Most samples of a record: 10 minutes at 1 kHz. identify needs about 0.85 kB per sample at its peak (measured:
#: 168 MB for 200,000 samples), so this bounds the memory near 0.5 GB; decimate a longer record or split it.
MAX_SAMPLES = 600_000
#: Fewest equations per base parameter (after exclusion and decimation).
MIN_EQUATIONS_PER_PARAMETER = 10
#: Half-width of the window around a slow sample in which a joint's equations are dropped, in cut-off periods
#: (1 / cutoff: the reach of the zero-phase filter's impulse response).
SIGN_WINDOW_PERIODS = 1.0


def _check_inputs(times, theta, tau, label: str = "") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    arrays = {}
    for name, x, shape in (("times", times, "(n,)"), ("theta", theta, "(n, 3)"), ("tau", tau, "(n, 3)")):
        try:
            a = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise IdentificationDataError(f"{label}{name} must be a real array of shape {shape}, got "
                                          f"{type(x).__name__}") from None
        arrays[name] = a
    t, th, tq = arrays["times"], arrays["theta"], arrays["tau"]
    if t.ndim != 1:
        raise IdentificationDataError(f"{label}times must have shape (n,), got {t.shape}")
    if t.size > MAX_SAMPLES:
        raise IdentificationDataError(f"{label}too long: {t.size} samples, at most {MAX_SAMPLES} (MAX_SAMPLES, 10 "
                                      "minutes at 1 kHz); decimate the record (keeping 10 x its bandwidth) or split it")
    for name, a in (("theta", th), ("tau", tq)):
        if a.shape != (t.size, 3):
            raise IdentificationDataError(f"{label}{name} must have shape (n, 3) = ({t.size}, 3) like times, got "
                                          f"{a.shape}")
    for name, a in (("times", t), ("theta", th), ("tau", tq)):
        bad = ~np.isfinite(a.reshape(t.size, -1)).all(axis=1) if t.size else np.zeros(0, bool)
        if bad.any():
            raise IdentificationDataError(f"{label}{name}: sample {int(np.flatnonzero(bad)[0])} is not finite (NaN or "
                                          f"inf); {int(bad.sum())} such sample(s)")
    if t.size < 3:
        raise IdentificationDataError(f"{label}too short: {t.size} samples")
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0]) + 1
        raise IdentificationDataError(f"{label}times must be strictly increasing: sample {i} at {t[i]!r} s follows "
                                      f"{t[i - 1]!r} s")
    return t, th, tq


def _uniform(t: np.ndarray, th: np.ndarray, tq: np.ndarray, label: str = "") -> tuple[float, np.ndarray, np.ndarray]:
    """Rate [Hz] and the data on a uniform grid (linear resampling if the steps jitter by more than 1e-6)."""
    dt = np.diff(t)
    h = float(np.median(dt))
    if dt.max() > 1.5 * h:
        i = int(np.argmax(dt))
        raise IdentificationDataError(f"{label}times: a gap of {dt[i]:.6g} s after sample {i} (median step {h:.6g} "
                                      "s); identify needs uniformly sampled data without dropped samples (split the "
                                      "record at the gap: identify_records)")
    if np.max(np.abs(dt - h)) > 0.01 * h:
        raise IdentificationDataError(f"{label}times: steps vary from {dt.min():.6g} to {dt.max():.6g} s (more than "
                                      f"1 % of the median {h:.6g} s); resample the data uniformly")
    n = int(round((t[-1] - t[0]) / h)) + 1
    grid = t[0] + h * np.arange(n)
    if np.max(np.abs(dt - h)) > 1e-6 * h:
        th = np.stack([np.interp(grid, t, th[:, j]) for j in range(3)], axis=1)
        tq = np.stack([np.interp(grid, t, tq[:, j]) for j in range(3)], axis=1)
    return 1.0 / h, th, tq


def _rolling_min(x: np.ndarray, half: int) -> np.ndarray:
    from scipy.ndimage import minimum_filter1d

    return minimum_filter1d(x, size=2 * half + 1, axis=0, mode="nearest")


def _scaled_condition(A: np.ndarray) -> tuple[float, np.ndarray]:
    norms = np.linalg.norm(A, axis=0)
    if np.any(norms == 0.0):
        v = (norms == 0.0).astype(float)
        return float("inf"), v
    _, s, Vt = np.linalg.svd(A / norms, full_matrices=False)
    return (float(s[0] / s[-1]) if s[-1] > 0 else float("inf")), Vt[-1]


def variance_inflation(A: np.ndarray) -> np.ndarray:
    """Variance inflation factors (k,) of the columns of A (m, k): diag((A_s^T A_s)^-1) with A_s the columns scaled
    to unit norm (the model has no intercept), i.e. 1 / (1 - R_k^2) of column k regressed on the others through
    the origin: 1 for a column orthogonal to the others, inf for one in their span."""
    norms = np.linalg.norm(A, axis=0)
    if np.any(norms == 0.0):
        return np.where(norms == 0.0, np.inf, np.nan)
    As = A / norms
    try:
        return np.diag(np.linalg.inv(As.T @ As))
    except np.linalg.LinAlgError:
        return np.full(A.shape[1], np.inf)


@dataclass
class _Record:
    """One record prepared for the fit: filtered states at every sample, filtered equations at the rows ``idx``."""

    t0: float
    rate: float
    cutoff: float
    step: int
    idx: np.ndarray
    thf: np.ndarray
    dth: np.ndarray
    Yf: np.ndarray
    tf: np.ndarray
    keep: np.ndarray
    band: float
    cache: dict = field(default_factory=dict)

    def filt(self, x: np.ndarray) -> np.ndarray:
        """x (n, ...) through the record's zero-phase filter, at the decimated rows."""
        return filtering.zero_phase(x, self.cutoff, self.rate)[self.idx]

    def stribeck(self, velocity, shape, derivatives: bool = False) -> np.ndarray:
        """Filtered Stribeck columns sgn(v) exp(-(|v| / v_s)^delta) (m, 3) per joint, with ``derivatives`` also
        their derivatives in log v_s and log delta: (m, 3, 3) [column, d/dlog v_s, d/dlog delta]."""
        v = self.dth
        u = np.abs(v) / velocity
        with np.errstate(divide="ignore", invalid="ignore"):
            ud = u**shape
            s = np.sign(v) * np.exp(-ud)
            if not derivatives:
                return self.filt(s)
            dv = s * shape * ud  # d/dlog v_s of -u^delta is delta u^delta
            dd = np.where(u > 0, -s * shape * ud * np.log(np.where(u > 0, u, 1.0)), 0.0)
        return self.filt(np.stack([s, dv, dd], axis=-1).reshape(v.shape[0], 9)).reshape(-1, 3, 3)

    def columns(self, model: str, velocity, shape, ratio, harmonics: int, stribeck=None) -> np.ndarray:
        """The filtered regressor (m, 3, 14 + n_extra) of ``model`` at these Stribeck velocities and shapes
        (``stribeck``: the filtered Stribeck columns (m, 3) if already computed)."""
        ne = n_extra(model, harmonics)
        if ne == 0:
            return self.Yf
        X = np.zeros(self.Yf.shape[:2] + (14 + ne,))
        X[..., :14] = self.Yf
        fs = self.stribeck(velocity, shape) if stribeck is None else stribeck
        for i in range(3):
            X[:, i, 14 + i] = fs[:, i]
        if model == "stribeck-ripple":
            key = ("ripple", harmonics, tuple(np.asarray(ratio, float)))
            if key not in self.cache:
                full = extra_columns("stribeck-ripple", self.thf, self.dth, np.ones(3), np.ones(3), ratio, harmonics)
                self.cache[key] = self.filt(full[..., 3:])
            X[..., 17:] = self.cache[key]
        return X

    @property
    def times(self) -> np.ndarray:
        return self.t0 + self.idx / self.rate


def _bandwidth_of(th: np.ndarray, rate: float, label: str) -> float:
    if th.shape[0] < MIN_SAMPLES:
        raise IdentificationDataError(f"{label}too short: {th.shape[0]} samples; need at least {MIN_SAMPLES} to "
                                      "estimate the motion's bandwidth and filter it (record longer)")
    band = filtering.bandwidth(th, rate)
    if band == 0.0:
        raise IdentificationError(f"{label}too poorly excited: the angles do not move (no joint's velocity has power "
                                  "above the encoder noise)")
    return band


def _prepare(t: np.ndarray, th: np.ndarray, tq: np.ndarray, rate: float, band: float, fc: float, min_speed: float,
             torque_delay: float, mounting: str, payload: Payload | None, data: DeviceData | None,
             length_set: str, label: str = "") -> _Record:
    """Steps 2-4 of the module docstring for one record."""
    edge = filtering.edge_samples(fc, rate)
    n = th.shape[0]
    if n <= 4 * edge + 10:
        raise IdentificationDataError(
            f"{label}too short: {n} samples ({n / rate:.3g} s); with the cut-off {fc:.3g} Hz the filters' ends take "
            f"{4 * edge} samples ({4 * edge / rate:.3g} s): record longer")
    thf = filtering.zero_phase(th, fc, rate)
    dth = filtering.differentiate(thf, rate)
    ddth = filtering.differentiate(dth, rate)
    step = max(1, int(rate // (2.0 * fc)))
    idx = np.arange(2 * edge, n - 2 * edge, step)
    if 3 * len(idx) < MIN_EQUATIONS_PER_PARAMETER * 14:
        raise IdentificationDataError(
            f"{label}too short: {n} samples ({n / rate:.3g} s) leave {len(idx)} sample(s) after the filters' ends "
            f"({2 * edge / rate:.3g} s each) and decimation to {rate / step:.3g} Hz (twice the cut-off {fc:.3g} Hz), "
            f"{3 * len(idx)} equations for 14 parameters; need at least {MIN_EQUATIONS_PER_PARAMETER * 14}: "
            "record longer")
    Y = np.empty((n, 3, 14))  # built in blocks, filtered joint by joint (bounds the peak memory, MAX_SAMPLES)
    for k in range(0, n, 50_000):
        Y[k:k + 50_000] = base_regressor(thf[k:k + 50_000], dth[k:k + 50_000], ddth[k:k + 50_000])
    Y[..., 6:8] *= gravity_sign(mounting)  # upside down: N(theta) = -(0, pi11 cos t2, pi12 sin t3)
    Yf = np.empty((len(idx), 3, 14))
    for j in range(3):
        Yf[:, j] = filtering.zero_phase(Y[:, j], fc, rate)[idx]
    del Y
    tf = filtering.zero_phase(tq, fc, rate)
    if torque_delay:  # the torque recorded at t acted at t + delay: compare tau(t - delay) with Y(t)
        grid = np.arange(tf.shape[0]) / rate
        tf = np.stack([np.interp(grid - torque_delay, grid, tf[:, j]) for j in range(3)], axis=1)
    if payload is not None:  # its torque at t, aligned with the regressor (not with the delayed torques)
        d = data or load_device_data()
        tf = tf - filtering.zero_phase(payload.torque(thf, dth, ddth, mounting, d.g, d.lengths(length_set)), fc, rate)
    keep = _rolling_min(np.abs(dth), int(np.ceil(SIGN_WINDOW_PERIODS * rate / fc))) >= min_speed  # (n, 3)
    return _Record(float(t[0]), rate, fc, step, idx, thf, dth, Yf, tf[idx], keep[idx], band)


def _prepare_records(records, cutoff, min_speed, torque_delay, mounting, payload, data, length_set,
                     what: str = "record") -> list[_Record]:
    """Check, resample and filter every (times, theta, tau) record with one cut-off (the largest bandwidth's)."""
    if isinstance(records, tuple) and len(records) == 3 and np.ndim(records[0]) == 1:
        raise IdentificationDataError(f"{what}s must be a list of (times, theta, tau) triples, got one triple: "
                                      "wrap it in a list, or call identify(times, theta, tau)")
    try:
        items = list(records)
    except TypeError:
        raise IdentificationDataError(f"{what}s must be a list of (times, theta, tau) triples, got "
                                      f"{type(records).__name__}") from None
    if not items:
        raise IdentificationDataError(f"{what}s: no record given")
    prepared = []
    for k, rec in enumerate(items):
        label = f"{what} {k}: " if len(items) > 1 else ""
        try:
            times, theta, tau = rec
        except (TypeError, ValueError):
            raise IdentificationDataError(f"{what} {k} must be a (times, theta, tau) triple") from None
        t, th, tq = _check_inputs(times, theta, tau, label)
        rate, th, tq = _uniform(t, th, tq, label)
        prepared.append((label, t, th, tq, rate, _bandwidth_of(th, rate, label)))
    band = max(p[5] for p in prepared)
    min_rate = min(p[4] for p in prepared)
    if cutoff is None:
        fc = filtering.cutoff_from_bandwidth(band, min_rate)
    else:
        fc = float(cutoff)
        if not (np.isfinite(fc) and 0 < fc < min_rate / 2):
            raise ValueError(f"cutoff must be a frequency in (0, {min_rate / 2:g}) Hz (below Nyquist), got {cutoff!r}")
    return [_prepare(t, th, tq, rate, b, fc, min_speed, torque_delay, mounting, payload, data, length_set, label)
            for label, t, th, tq, rate, b in prepared]


# --- the fit --------------------------------------------------------------------------------------------------


@dataclass
class _System:
    """The stacked equations: A (N, p), y (N,), joint (N,), record (N,), row (N,) (decimated time index); dz (N, 6):
    for the Stribeck models, the derivatives of each row's Stribeck column in log v_s and log delta of its joint
    (columns 0-2 and 3-5)."""

    A: np.ndarray
    y: np.ndarray
    joint: np.ndarray
    record: np.ndarray
    row: np.ndarray
    dz: np.ndarray | None = None


def _system(recs: list[_Record], model: str, velocity, shape, ratio, harmonics: int,
            derivatives: bool = False) -> _System:
    As, ys, js, rs, rows, dzs = [], [], [], [], [], []
    for r_id, rec in enumerate(recs):
        S = rec.stribeck(velocity, shape, True) if derivatives else None
        X = rec.columns(model, velocity, shape, ratio, harmonics, None if S is None else S[..., 0])
        for j in range(3):
            k = np.flatnonzero(rec.keep[:, j])
            As.append(X[k, j])
            ys.append(rec.tf[k, j])
            js.append(np.full(k.size, j))
            rs.append(np.full(k.size, r_id))
            rows.append(k)
            if S is not None:
                d = np.zeros((k.size, 6))
                d[:, j], d[:, 3 + j] = S[k, j, 1], S[k, j, 2]
                dzs.append(d)
    return _System(np.vstack(As), np.concatenate(ys), np.concatenate(js), np.concatenate(rs), np.concatenate(rows),
                   np.vstack(dzs) if dzs else None)


def _lstsq(A: np.ndarray, y: np.ndarray, w_rows: np.ndarray) -> np.ndarray:
    return np.linalg.lstsq(A * w_rows[:, None], y * w_rows, rcond=None)[0]


def _joint_rms(r: np.ndarray, joint: np.ndarray) -> np.ndarray:
    return np.array([np.sqrt(np.mean(r[joint == j] ** 2)) if np.any(joint == j) else 0.0 for j in range(3)])


def _weights(method: str, r: np.ndarray, joint: np.ndarray) -> np.ndarray:
    if method == "ols":
        return np.ones(3)
    sig = _joint_rms(r, joint)
    return 1.0 / np.maximum(sig, 1e-12 * max(sig.max(), 1e-300))


def newey_west(scores: np.ndarray, lags: int) -> np.ndarray:
    """Long-run covariance sum_{|l| <= L} (1 - |l| / (L + 1)) Gamma_l of the score rows (T, p) (Newey & West 1987,
    Bartlett weights: positive semi-definite for every L)."""
    S = scores.T @ scores
    for l in range(1, lags + 1):
        G = scores[l:].T @ scores[:-l]
        S += (1.0 - l / (lags + 1.0)) * (G + G.T)
    return S


def default_lags(n_rows: int) -> int:
    """Newey-West's rule of thumb floor(4 (T / 100)^(2/9)) lags for T time rows (at least 2)."""
    return max(2, int(np.floor(4.0 * (n_rows / 100.0) ** (2.0 / 9.0))))


def _sandwich(G: np.ndarray, r: np.ndarray, sys: _System, recs: list[_Record], lags: int | None
              ) -> tuple[np.ndarray, int]:
    """H^-1 S H^-1 for the weighted residuals r (N,) with weighted Jacobian G (N, p) (module docstring, step 6)."""
    H = G.T @ G
    Hi = np.linalg.inv(H)
    S = np.zeros_like(H)
    L = 0
    for r_id, rec in enumerate(recs):
        sel = sys.record == r_id
        T = rec.idx.size
        sc = np.zeros((T, G.shape[1]))
        np.add.at(sc, sys.row[sel], G[sel] * r[sel, None])
        L = default_lags(T) if lags is None else int(lags)
        S += newey_west(sc, L)
    cov = Hi @ S @ Hi
    return 0.5 * (cov + cov.T), L


@dataclass
class _Fit:
    x: np.ndarray  # linear parameters (14 + n_extra)
    z: np.ndarray  # log Stribeck velocity (3), log shape (3); empty for coulomb-viscous
    w: np.ndarray  # joint weights (3,)
    sys: _System
    cov_full: np.ndarray  # covariance of (x, velocity, shape)
    cov_iid: np.ndarray  # white-residual covariance of x
    info_iid: np.ndarray  # its inverse, formed directly (A^T W^2 A / sigma^2: no second inversion)
    lags: int


def _nonlinear(recs, model, ratio, harmonics, w) -> np.ndarray:
    """Stribeck velocities and shapes (log, 6,): a coarse grid per joint (delta = 2, the rest linear: variable
    projection), then the whole least-squares problem (linear and nonlinear parameters together) by a bounded
    trust-region Gauss-Newton with the analytic Jacobian (the Stribeck columns' derivatives, filtered alike)."""
    from scipy.optimize import least_squares

    lo = np.log([VELOCITY_BOUNDS[0]] * 3 + [SHAPE_BOUNDS[0]] * 3)
    hi = np.log([VELOCITY_BOUNDS[1]] * 3 + [SHAPE_BOUNDS[1]] * 3)

    def projected_cost(z):
        s = _system(recs, model, np.exp(z[:3]), np.exp(z[3:]), ratio, harmonics)
        wr = w[s.joint]
        x = _lstsq(s.A, s.y, wr)
        return float(np.sum(((s.y - s.A @ x) * wr) ** 2))

    z = np.log([0.3, 0.3, 0.3, 2.0, 2.0, 2.0])
    grid = np.log(np.geomspace(0.05, 2.0, 7))
    for i in range(3):  # coordinate search on each joint's Stribeck velocity
        costs = []
        for g in grid:
            zz = z.copy()
            zz[i] = g
            costs.append(projected_cost(zz))
        z[i] = grid[int(np.argmin(costs))]
    s0 = _system(recs, model, np.exp(z[:3]), np.exp(z[3:]), ratio, harmonics)
    x0 = _lstsq(s0.A, s0.y, w[s0.joint])
    nx = x0.size
    memo: dict = {}

    def system(p):
        key = p[nx:].tobytes()
        if key not in memo:
            memo.clear()
            memo[key] = _system(recs, model, np.exp(p[nx:nx + 3]), np.exp(p[nx + 3:]), ratio, harmonics, True)
        return memo[key]

    def fun(p):
        sy = system(p)
        return (sy.A @ p[:nx] - sy.y) * w[sy.joint]

    def jac(p):
        sy = system(p)
        dF = np.concatenate([p[14:17], p[14:17]])  # F_s - F_c of each column's joint
        return np.hstack([sy.A, sy.dz * dF]) * w[sy.joint][:, None]

    p0 = np.concatenate([x0, np.clip(z, lo + 1e-9, hi - 1e-9)])
    bounds = (np.concatenate([np.full(nx, -np.inf), lo]), np.concatenate([np.full(nx, np.inf), hi]))
    sol = least_squares(fun, p0, jac=jac, bounds=bounds, method="trf", x_scale="jac", xtol=1e-10, ftol=1e-12,
                        max_nfev=200)
    return sol.x[nx:]


def _fit(recs: list[_Record], model: str, method: str, ratio, harmonics: int, lags: int | None,
         z: np.ndarray | None = None, weights: np.ndarray | None = None) -> _Fit:
    """Steps 5-6 of the module docstring on the prepared records (``z`` and ``weights`` fixed if given)."""
    stribeck = model != "coulomb-viscous"
    zz = (np.log([0.3, 0.3, 0.3, 2.0, 2.0, 2.0]) if stribeck else np.zeros(0)) if z is None else z

    def system(zv, derivatives=False):
        return _system(recs, model, np.exp(zv[:3]) if stribeck else None, np.exp(zv[3:]) if stribeck else None,
                       ratio, harmonics, derivatives and stribeck)

    sys = system(zz)
    if weights is None:
        x_ols = _lstsq(sys.A, sys.y, np.ones(sys.y.size))
        w = _weights(method, sys.y - sys.A @ x_ols, sys.joint)
    else:
        w = weights
    if stribeck and z is None:
        zz = _nonlinear(recs, model, ratio, harmonics, w)
        if weights is None:
            sys = system(zz)
            x_ols = _lstsq(sys.A, sys.y, np.ones(sys.y.size))
            w = _weights(method, sys.y - sys.A @ x_ols, sys.joint)
    sys = system(zz, derivatives=True)
    wr = w[sys.joint]
    x = _lstsq(sys.A, sys.y, wr)
    r = (sys.y - sys.A @ x) * wr
    G = sys.A * wr[:, None]
    if stribeck:  # the nonlinear parameters' columns of the Jacobian, in the values v_s, delta (chain rule)
        dF = np.concatenate([x[14:17], x[14:17]])
        G = np.hstack([G, sys.dz * dF / np.exp(zz)[None, :] * wr[:, None]])
    dof = max(sys.y.size - G.shape[1], 1)
    try:
        cov_full, L = _sandwich(G, r, sys, recs, lags)
        info_iid = sys.A.T @ (sys.A * (wr**2)[:, None]) / (float(r @ r) / dof)
        cov_iid = np.linalg.inv(info_iid)
    except np.linalg.LinAlgError:
        raise IdentificationError("too poorly excited: the equations do not determine the friction model's "
                                  f"parameters ({model}); fit a simpler friction_model") from None
    return _Fit(x, zz, w, sys, cov_full, cov_iid, info_iid, L)


def _enough_equations(recs: list[_Record]) -> bool:
    """Whether the records' kept equations suffice for a fit (the test of :func:`_equation_counts_ok`)."""
    counts = [int(sum(np.sum(rec.keep[:, j]) for rec in recs)) for j in range(3)]
    return sum(counts) >= MIN_EQUATIONS_PER_PARAMETER * 14 and min(counts) >= MIN_EQUATIONS_PER_PARAMETER


def _equation_counts_ok(recs: list[_Record], min_speed: float) -> None:
    counts = [int(sum(np.sum(rec.keep[:, j]) for rec in recs)) for j in range(3)]
    n_eq = sum(counts)
    if n_eq < MIN_EQUATIONS_PER_PARAMETER * 14 or min(counts) < MIN_EQUATIONS_PER_PARAMETER:
        rate = recs[0].rate / recs[0].step
        raise IdentificationError(
            f"too poorly excited: {counts} usable equations per joint after dropping speeds below {min_speed} "
            f"rad/s and decimating to {rate:.3g} Hz; need at least {MIN_EQUATIONS_PER_PARAMETER} per joint "
            f"and {MIN_EQUATIONS_PER_PARAMETER * 14} in all: record longer or move faster")
