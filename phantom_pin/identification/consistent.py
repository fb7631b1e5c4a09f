"""The physically consistent fit: segment bodies (and dissipative friction) that best explain the torques.

The least-squares estimate beta_hat of the 14 base parameters, with information matrix I = A^T W^2 A / sigma^2
(phantom_pin.identification.estimation), defines the fit's cost up to a constant as the Mahalanobis distance
(beta - beta_hat)^T I (beta - beta_hat). Here beta is a function of the five segment bodies of
phantom_description.inertia (masses, COM offsets, second moments about the COM; eq. (10) through
inertia.pi_segments, then base_parameters) and of the six friction values, and the bodies are kept physical
by construction:

    m >= MASS_MARGIN,   S_i = 1.01 m t^2 / 12 + u_i with u_i >= 0   (t = MIN_THICKNESS, the 2 mm slab margin),
    turret Iyy = 4 (1.01 m_g t^2 / 12) + u_g (its drum shape: Sx = Sz = Iyy / 2, Sy = Iyy / 4; mass from the prior),
    Coulomb pi13..15 >= 0 and viscous pi16..18 >= 0 (friction that dissipates at every speed).

The bodies have 21 free values but the torques see only 8 combinations, so a small pull towards the prior
bodies (inertia.prior_bodies, weight ``REGULARISATION`` in units of relative deviation against 1 standard
deviation of the fit) picks, among the bodies that fit equally well, those closest to the prior, as the URDF's
inertia solution does (docs/inertias.md). When beta_hat itself is realisable the consistent fit reproduces it
to a tiny fraction of its standard deviations; when it is not, the fit moves to the nearest realisable point in
the metric of the data. Solved with scipy.optimize.least_squares (trust region, bounds).
"""

from __future__ import annotations

import numpy as np

from phantom_description.device_data import DeviceData
from phantom_description.inertia import MASS_MARGIN, MIN_THICKNESS, Body, pi_segments, prior_bodies

from ..base_parameters import base_parameters

__all__ = ["fit_consistent", "REGULARISATION"]

#: Weight of the pull towards the prior bodies (relative deviation per unit Mahalanobis distance).
REGULARISATION = 1e-3
_SEGMENTS = ("a", "b", "cd", "ef")


def _slab(m: float) -> float:
    return 1.01 * m * MIN_THICKNESS**2 / 12.0


def _bodies(x: np.ndarray, m_g: float) -> dict[str, Body]:
    out = {}
    for k, name in enumerate(_SEGMENTS):
        m, s, u1, u2, u3 = x[5 * k: 5 * k + 5]
        out[name] = Body(name, float(m), float(s), tuple(float(_slab(m) + u) for u in (u1, u2, u3)))
    iyy = 4.0 * _slab(m_g) + x[20]
    out["g"] = Body("g", m_g, 0.0, (iyy / 2, iyy / 4, iyy / 2))
    return out


def fit_consistent(beta_hat, information, data: DeviceData, length_set: str = "default",
                   regularisation: float = REGULARISATION) -> tuple[dict[str, Body], np.ndarray]:
    """Physically consistent bodies and dissipative friction (6,) closest to ``beta_hat`` (14,) in the metric
    ``information`` (14, 14) (module docstring). Every body is checked (Body.check_physical) before returning.
    """
    from scipy.optimize import least_squares

    beta_hat = np.asarray(beta_hat, dtype=float)
    info = np.asarray(information, dtype=float)
    R = np.linalg.cholesky(0.5 * (info + info.T)).T  # R^T R = info
    L, g = data.lengths(length_set), data.g
    prior = prior_bodies(data, length_set)
    m_g = prior["g"].mass
    x0, scale = [], []
    for name in _SEGMENTS:
        b = prior[name]
        x0 += [b.mass, b.s] + [max(v - _slab(b.mass), 0.0) for v in b.second_moments]
        tr = sum(b.second_moments)
        scale += [b.mass, max(abs(b.s), 1e-2), tr, tr, tr]
    iyy_g = prior["g"].inertia_com[1, 1]
    x0.append(max(iyy_g - 4.0 * _slab(m_g), 0.0))
    scale.append(iyy_g)
    x0 += list(np.clip(beta_hat[8:], 0.0, None))
    x0, scale = np.array(x0), np.array(scale)
    n_body = 21
    lower = np.full(x0.size, -np.inf)
    for k in range(4):
        lower[5 * k] = MASS_MARGIN
        lower[5 * k + 2: 5 * k + 5] = 0.0
    lower[20:] = 0.0
    x0 = np.maximum(x0, lower)
    ref = x0[:n_body].copy()

    def beta_of(x: np.ndarray) -> np.ndarray:
        pi = np.concatenate([pi_segments(_bodies(x, m_g), L, g), x[n_body:]])
        return base_parameters(pi)

    def residuals(x: np.ndarray) -> np.ndarray:
        return np.concatenate([R @ (beta_of(x) - beta_hat), regularisation * (x[:n_body] - ref) / scale])

    x_scale = np.concatenate([scale, np.maximum(np.abs(beta_hat[8:]), 1e-4)])
    res = least_squares(residuals, x0, bounds=(lower, np.inf), x_scale=x_scale, method="trf",
                        xtol=1e-9, ftol=1e-9, gtol=1e-9, max_nfev=2000)
    if not res.success:
        import warnings

        warnings.warn(f"consistent fit: the solver stopped before convergence ({res.message}); the bodies are "
                      "physical but may not be the best fit", RuntimeWarning, stacklevel=3)
    bodies = _bodies(res.x, m_g)
    for b in bodies.values():
        b.check_physical()
    return bodies, np.array(res.x[n_body:])
