"""Diagnostics of an identification: do the residuals show structure the model cannot explain?

A fit whose model is right leaves residuals that are the filtered noise: at the noise floor, white apart from
the correlation the filter itself introduces, and unrelated to the velocity and the position. Per joint
equation i (the fitted, filtered, decimated equations; phantom_pin.identification.estimation):

- **noise floor** sigma_n,i: the residual's difference-based variance (von Neumann 1941; Rice 1984),
  sigma_n^2 = mean((r_{k+1} - r_k)^2) / (2 (1 - rho_1)) over consecutive fitted rows, rho_1 the autocorrelation
  that the zero-phase filter gives white noise at one decimation step (computed from its impulse response).
  Structure slower than the step cancels in the differences, so ``floor_ratio`` = RMS(r) / sigma_n is about 1
  (measured 0.8-1.05) when the model explains everything but noise and grows with unexplained slow structure;
- **whiteness**: the residual's autocorrelation at lags 1..``WHITENESS_LAGS`` against the filter's own,
  summarised as the long-run variance ratio (1 + 2 sum rho_l) / (1 + 2 sum rho_filter,l): about 1 for filtered
  white noise, large for slow structure (``correlation_ratio``);
- **structure against velocity and position**: augmented-regression (score) tests. Candidate columns, filtered
  like the regressor, are added to joint i's equations and their coefficients tested jointly (Wald, with the
  Newey-West covariance of the fit): low-speed friction sgn(v) exp(-(|v| / v0)^2) for v0 = 0.15, 0.3, 0.6
  rad/s (a Stribeck effect near the zero crossings, which Coulomb-viscous friction cannot follow); velocity
  v |v| and v^3 (viscous friction that is not linear); position cos / sin(k phi_i), k = 1..3 of the motor angle
  phi_i = r_i theta_i (ripple of the capstan, cogging) and cos / sin(k theta_i), k = 1, 2 of the joint angle
  (gravity or geometry the model lacks: a tilted mounting, an undeclared payload, an encoder offset). Candidate
  directions already in the model's span are removed first. ``structure[cause]`` holds (statistic, degrees of
  freedom, p-value, fraction of the residual RMS the candidates explain).

:class:`ModelMismatchWarning` (``joint``, ``cause``), once per joint with the strongest cause, when a structure
test has p < ``MISMATCH_P`` **and** its candidates explain at least ``MISMATCH_EFFECT`` of the residual RMS (so a
very long record does not warn about structure too small to matter), or else when ``correlation_ratio`` exceeds
``MISMATCH_CORRELATION`` or ``floor_ratio`` exceeds ``MISMATCH_FLOOR``. The causes (``MISMATCH_CAUSES``) and what
to do about each: docs/identification.md.

The excitation (independent of the noise): the condition number of the column-scaled regressor, and per base
parameter its variance inflation factor 1 / (1 - R_k^2) (``IdentificationResult.vif``, "well excited" when at
most 10): a parameter whose column is nearly a combination of the others needs a richer motion; one that is well
excited but imprecise needs a longer record (its standard deviation falls as 1 / sqrt(T)).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import ModelMismatchWarning
from . import filtering
from .equations import _lstsq, _sandwich

__all__ = ["Diagnostics", "MISMATCH_CAUSES", "MISMATCH_P", "MISMATCH_EFFECT", "MISMATCH_CORRELATION",
           "MISMATCH_FLOOR", "WHITENESS_LAGS", "ModelMismatchWarning", "analyse", "warn_mismatch", "filter_autocorrelation"]

#: The causes a ModelMismatchWarning names (docs/identification.md: what each means, what to do).
MISMATCH_CAUSES = ("low-speed friction", "velocity", "position", "correlation", "noise floor")
#: p-value below which a structure test counts: 1e-9 (chi-square 44 on 3, 52 on 6 degrees of freedom). On short
#: records the Newey-West covariance is optimistic and the statistics of a model that is right run up to 1.6 x
#: their degrees of freedom (measured: 38 on 6 dof in 6 s of data), so 1e-6 (36 on 6) would warn falsely; a model
#: that is wrong gives hundreds to tens of thousands (docs/identification.md).
MISMATCH_P = 1e-9
#: Smallest fraction of the residual RMS the candidate structure must explain to warn (scripts/
#: identification_monte_carlo.py, 20 devices each: a right model's strongest structure explained at most 4.8 %,
#: every mismatched run's at least 69 %).
MISMATCH_EFFECT = 0.10
#: Long-run variance ratio above which the residuals count as correlated (measured: at most 1.97 with a right
#: model, 5.4-9 on mismatched runs).
MISMATCH_CORRELATION = 2.0
#: floor_ratio above which the residual counts as above its noise floor (measured: at most 1.05 with a right model,
#: up to 4.8 on mismatched runs).
MISMATCH_FLOOR = 1.5
#: Lags (decimated rows) of the whiteness summary: about 6 / (2 cut-off), past the filter's own correlation.
WHITENESS_LAGS = 6
#: Stribeck velocities [rad/s] of the low-speed candidates.
LOW_SPEED_CANDIDATES = (0.15, 0.3, 0.6)
_JOINTS = ("theta1", "theta2", "theta3")


@dataclass(frozen=True)
class Diagnostics:
    """The residual analysis of one fit (module docstring), per joint equation (arrays (3,)).

    ``residual_rms`` [N m]; ``noise_floor`` sigma_n [N m]; ``floor_ratio``; ``correlation_ratio``;
    ``autocorrelation`` (3, L) and ``filter_autocorrelation`` (L,): measured and expected for filtered white noise;
    ``structure``: {cause: list of 3 dicts (statistic, dof, p, effect) per joint; "position" also lists
    "motor" and "joint" parts}; ``mismatches``: the (joint, cause, message) the fit warns about (empty when the
    model explains the data); ``velocity_bins``: residual RMS per joint in |dtheta| bins (edges [rad/s], (3, nb)).
    """

    residual_rms: np.ndarray
    noise_floor: np.ndarray
    floor_ratio: np.ndarray
    correlation_ratio: np.ndarray
    autocorrelation: np.ndarray
    filter_autocorrelation: np.ndarray
    structure: dict
    mismatches: tuple = field(default_factory=tuple)
    velocity_edges: np.ndarray | None = None
    velocity_bins: np.ndarray | None = None

    @property
    def ok(self) -> bool:
        """True if no mismatch was found."""
        return not self.mismatches

    def summary(self) -> str:
        """A few lines: per joint residual against the noise floor, whiteness, and the mismatches found."""
        lines = []
        for i in range(3):
            s = self.structure
            lines.append(f"joint {i + 1}: residual {1e3 * self.residual_rms[i]:.3g} mN m, noise floor "
                         f"{1e3 * self.noise_floor[i]:.3g} mN m (ratio {self.floor_ratio[i]:.2f}), correlation ratio "
                         f"{self.correlation_ratio[i]:.2f}; structure p-values: low-speed "
                         f"{s['low-speed friction'][i]['p']:.2g}, velocity {s['velocity'][i]['p']:.2g}, position "
                         f"{s['position'][i]['p']:.2g}")
        if self.mismatches:
            lines += [f"model mismatch, {j} ({c}): {m}" for j, c, m in self.mismatches]
        else:
            lines.append("no model mismatch found: the residuals are at the noise floor, white and without structure")
        return "\n".join(lines)


def filter_autocorrelation(cutoff: float, rate: float, step: int, lags: int) -> np.ndarray:
    """Autocorrelation (lags + 1,) at lags 0..lags decimated rows (``step`` samples each) of white noise through the
    identification's zero-phase filter (phantom_pin.identification.filtering.zero_phase)."""
    half = int(np.ceil(20.0 * rate / cutoff)) + step * lags
    imp = np.zeros(2 * half + 1)
    imp[half] = 1.0
    h = filtering.zero_phase(imp, cutoff, rate)
    ac = np.correlate(h, h, "full")[len(h) - 1:]
    return ac[np.arange(lags + 1) * step] / ac[0]


def _candidates(cause: str, rec, i: int, ratio) -> np.ndarray:
    """Candidate columns (n, c) of ``cause`` for joint i's equation, from the record's filtered states."""
    v, th = rec.dth[:, i], rec.thf[:, i]
    if cause == "low-speed friction":
        return np.stack([np.sign(v) * np.exp(-(np.abs(v) / v0) ** 2) for v0 in LOW_SPEED_CANDIDATES], axis=1)
    if cause == "velocity":
        return np.stack([v * np.abs(v), v**3], axis=1)
    if cause == "motor angle":
        return np.stack([f(k * ratio[i] * th) for k in (1, 2, 3) for f in (np.cos, np.sin)], axis=1)
    return np.stack([f(k * th) for k in (1, 2) for f in (np.cos, np.sin)], axis=1)  # joint angle


def _structure_test(recs, fit, cause: str, i: int, ratio) -> dict:
    from scipy.stats import chi2

    sys = fit.sys
    C = np.zeros((sys.y.size, 0))
    parts = []
    for r_id, rec in enumerate(recs):
        Cf = rec.filt(_candidates(cause, rec, i, ratio))
        sel = np.flatnonzero((sys.record == r_id) & (sys.joint == i))
        parts.append((sel, Cf[sys.row[sel]]))
    C = np.zeros((sys.y.size, parts[0][1].shape[1]))
    for sel, c in parts:
        C[sel] = c
    wr = fit.w[sys.joint]
    Aw, Cw = sys.A * wr[:, None], C * wr[:, None]
    Q, _ = np.linalg.qr(Aw)
    Cp = Cw - Q @ (Q.T @ Cw)
    usable = np.linalg.norm(Cp, axis=0) > 1e-3 * np.maximum(np.linalg.norm(Cw, axis=0), 1e-300)
    if not np.any(usable):
        return {"statistic": 0.0, "dof": 0, "p": 1.0, "effect": 0.0}
    C = C[:, usable]
    A = np.hstack([sys.A, C])
    x = _lstsq(A, sys.y, wr)
    r = (sys.y - A @ x) * wr
    r0 = (sys.y - sys.A @ fit.x) * wr
    cov, _ = _sandwich(A * wr[:, None], r, sys, recs, fit.lags)
    p = sys.A.shape[1]
    b = x[p:]
    try:
        stat = float(b @ np.linalg.solve(cov[p:, p:], b))
    except np.linalg.LinAlgError:
        stat = 0.0
    j = sys.joint == i
    effect = float(1.0 - np.sqrt(np.sum(r[j] ** 2) / max(np.sum(r0[j] ** 2), 1e-300)))
    k = int(C.shape[1])
    return {"statistic": stat, "dof": k, "p": float(chi2.sf(stat, k)), "effect": max(effect, 0.0)}


def _floor_and_whiteness(recs, fit) -> tuple[np.ndarray, ...]:
    sys = fit.sys
    r = sys.y - sys.A @ fit.x
    L = WHITENESS_LAGS
    rho_f = filter_autocorrelation(recs[0].cutoff, recs[0].rate, recs[0].step, L)
    floor, acs = np.zeros(3), np.zeros((3, L))
    for i in range(3):
        d2, prods, sq, counts = [], np.zeros(L), 0.0, np.zeros(L)
        for r_id, rec in enumerate(recs):
            sel = (sys.record == r_id) & (sys.joint == i)
            full = np.full(rec.idx.size, np.nan)
            full[sys.row[sel]] = r[sel]
            dd = np.diff(full)
            d2.append(dd[np.isfinite(dd)] ** 2)
            sq += float(np.nansum(full**2))
            for l in range(1, L + 1):
                pr = full[l:] * full[:-l]
                ok = np.isfinite(pr)
                prods[l - 1] += float(pr[ok].sum())
                counts[l - 1] += int(ok.sum())
        n = int(np.sum(sys.joint == i))
        c0 = sq / max(n, 1)
        acs[i] = prods / np.maximum(counts, 1) / max(c0, 1e-300)
        dcat = np.concatenate(d2) if d2 else np.zeros(0)
        floor[i] = np.sqrt(np.mean(dcat) / (2.0 * (1.0 - rho_f[1]))) if dcat.size else np.nan
    ratio_corr = (1.0 + 2.0 * acs.sum(axis=1)) / (1.0 + 2.0 * rho_f[1:].sum())
    return floor, acs, rho_f[1:], ratio_corr


def _velocity_bins(recs, fit, edges) -> np.ndarray:
    sys = fit.sys
    r = sys.y - sys.A @ fit.x
    v = np.concatenate([recs[rid].dth[recs[rid].idx][sys.row[sys.record == rid], sys.joint[sys.record == rid]]
                        for rid in range(len(recs))])
    # rows of sys are ordered record by record, so the concatenation above is aligned with them
    out = np.full((3, len(edges) - 1), np.nan)
    for i in range(3):
        for b in range(len(edges) - 1):
            s = (sys.joint == i) & (np.abs(v) >= edges[b]) & (np.abs(v) < edges[b + 1])
            if np.sum(s) >= 5:
                out[i, b] = np.sqrt(np.mean(r[s] ** 2))
    return out


def _hint(cause: str, part: str = "") -> str:
    return {
        "low-speed friction": "friction near the zero crossings that Coulomb-viscous cannot follow (a Stribeck "
                              "effect): fit friction_model='stribeck'",
        "velocity": "friction that is not linear in the speed: fit friction_model='stribeck' or check the record's "
                    "torque delay",
        "position": ("a torque periodic in the motor angle (capstan ripple): fit friction_model='stribeck-ripple'"
                     if part == "motor" else
                     "a torque periodic in the joint angle the model lacks (gravity or geometry: a tilted mounting, "
                     "an undeclared payload, an encoder offset): check mounting= and payload="),
        "correlation": "slow structure in the residuals that no tested cause explains (unmodelled dynamics, a "
                       "wrong torque delay, a payload): do not trust the standard deviations",
        "noise floor": "the residuals are above the noise floor: the model leaves out something that is not noise",
    }[cause]


def analyse(result, recs, fit, ratio) -> Diagnostics:
    """The diagnostics of a fit (module docstring): called by identify_records on its prepared records, with the
    transmission ratios ``ratio`` (3,) of the motor angle."""
    floor, acs, rho_f, corr = _floor_and_whiteness(recs, fit)
    rms = result.residual_rms
    with np.errstate(divide="ignore", invalid="ignore"):
        floor_ratio = rms / floor
    structure: dict = {c: [] for c in ("low-speed friction", "velocity", "position")}
    for i in range(3):
        structure["low-speed friction"].append(_structure_test(recs, fit, "low-speed friction", i, ratio))
        structure["velocity"].append(_structure_test(recs, fit, "velocity", i, ratio))
        motor = _structure_test(recs, fit, "motor angle", i, ratio)
        joint = _structure_test(recs, fit, "joint angle", i, ratio)
        best = motor if motor["p"] <= joint["p"] else joint
        structure["position"].append(dict(best, part="motor" if best is motor else "joint", motor=motor, joint=joint))
    mismatches = []
    for i in range(3):
        found = []
        for cause in ("low-speed friction", "velocity", "position"):
            t = structure[cause][i]
            if t["p"] < MISMATCH_P and t["effect"] >= MISMATCH_EFFECT:
                found.append((t["statistic"] / max(t["dof"], 1), cause, t))
        name = _JOINTS[i]
        if found:
            found.sort(key=lambda f: -f[0])
            _, cause, t = found[0]
            others = ", ".join(c for _, c, _ in found[1:])
            msg = (f"the residuals of joint {i + 1} ({name}) show {cause} structure the {result.friction_model} model "
                   f"cannot explain (Wald {t['statistic']:.3g} on {t['dof']} dof, p = {t['p']:.2g}; it explains "
                   f"{100 * t['effect']:.0f} % of the residual RMS){'; also ' + others if others else ''}: "
                   f"{_hint(cause, t.get('part', ''))}")
            mismatches.append((name, cause, msg))
        elif corr[i] > MISMATCH_CORRELATION:
            mismatches.append((name, "correlation", f"the residuals of joint {i + 1} ({name}) are correlated beyond "
                               f"the filter's own (long-run variance ratio {corr[i]:.2f}): {_hint('correlation')}"))
        elif floor_ratio[i] > MISMATCH_FLOOR:
            mismatches.append((name, "noise floor", f"the residual of joint {i + 1} ({name}) is {floor_ratio[i]:.2f} x "
                               f"its noise floor ({1e3 * floor[i]:.3g} mN m): {_hint('noise floor')}"))
    edges = np.array([0.0, 0.2, 0.5, 1.0, 2.0, np.inf])
    return Diagnostics(residual_rms=np.array(rms), noise_floor=floor, floor_ratio=floor_ratio,
                       correlation_ratio=corr, autocorrelation=acs, filter_autocorrelation=rho_f,
                       structure=structure, mismatches=tuple(mismatches), velocity_edges=edges,
                       velocity_bins=_velocity_bins(recs, fit, edges))


def warn_mismatch(diagnostics: Diagnostics, stacklevel: int = 2) -> None:
    """One :class:`ModelMismatchWarning` per mismatch of ``diagnostics`` (joint and cause as attributes)."""
    for joint, cause, msg in diagnostics.mismatches:
        warnings.warn(ModelMismatchWarning(msg, joint=joint, cause=cause), stacklevel=stacklevel + 1)
