"""Identifiable (base) parameters of the paper's model: which combinations of pi the torques determine.

The 12 columns of Y_d (eq. 9a-9c, errata E3-E5) obey four exact linear relations for every state::

    y_.8 = y_.5 + 2 y_.4,   y_.9 = y_.3 + 2 y_.1,   y_.2 + y_.3 = 2 y_.7,   y_.5 + y_.6 = 2 y_.7,

so rank Y_d = 8 and rank Y = 8 + 6 = 14 (friction columns are independent): no experiment can
separate the 18 values of Table 2, only the 14 base parameters beta = K pi. The basis chosen here is
the coefficients of the closed-form M and N (phantom_pin.closed_form.mass_matrix)::

    M11 = beta_A + beta_B2 cos 2t2 + beta_B3 cos 2t3 + 2 pi10 cos t2 sin t3,
    M22 = beta_D2, M33 = beta_D3, M23 = -pi10 sin(t2 - t3), N = (0, pi11 cos t2, pi12 sin t3),

plus the six friction parameters. The names, BASE_MATRIX and the combinations live in
phantom_description.base_parameters (re-exported here); this module adds the regressor side.
Explanation, ranks and Table 2's values: docs/parameters.md.
"""

from __future__ import annotations

import numpy as np

from phantom_description.base_parameters import (
    BASE_DEFINITIONS,
    BASE_MATRIX,
    BASE_NAMES,
    PHYSICAL_FROM_BASE,
    PHYSICAL_NAMES,
    physical_combinations,
)
from phantom_description.base_parameters import base_parameters as _base_parameters

from .closed_form import PI, regressor

__all__ = [
    "BASE_NAMES",
    "BASE_DEFINITIONS",
    "BASE_MATRIX",
    "PHYSICAL_NAMES",
    "PHYSICAL_FROM_BASE",
    "physical_combinations",
    "COLUMN_RELATIONS",
    "RANK_RTOL",
    "base_parameters",
    "base_regressor",
    "fit_base_parameters",
    "numerical_rank",
    "regressor_ranks",
    "representative_pi",
    "TABLE2_BASE",
]

#: Rows n with Y_d @ n = 0 for every state (columns pi1..pi12): the four relations above, shape (4, 12).
COLUMN_RELATIONS: np.ndarray = np.array([
    [0, 0, 0, 2, 1, 0, 0, -1, 0, 0, 0, 0],   # y8 = y5 + 2 y4
    [2, 0, 1, 0, 0, 0, 0, 0, -1, 0, 0, 0],   # y9 = y3 + 2 y1
    [0, 1, 1, 0, 0, 0, -2, 0, 0, 0, 0, 0],   # y2 + y3 = 2 y7
    [0, 0, 0, 0, 1, 1, -2, 0, 0, 0, 0, 0],   # y5 + y6 = 2 y7
], dtype=float)
COLUMN_RELATIONS.setflags(write=False)

#: Relative singular-value threshold of :func:`numerical_rank`. Regressor entries are O(1) for states with
#: O(1) rates, so exact null directions give sigma / sigma_max ~ 1e-16 (rounding), while the smallest
#: true singular value over 200 random states is ~0.1 of the largest; 1e-9 sits far from both.
RANK_RTOL = 1e-9


def base_parameters(pi=PI) -> np.ndarray:
    """Base parameters beta (14,) = BASE_MATRIX @ pi of the 18 parameters pi (eq. 17), names BASE_NAMES.

    The one implementation is phantom_description.base_parameters.base_parameters (default here: Table 2).
    """
    return _base_parameters(PI if pi is None else pi)


def representative_pi(beta) -> np.ndarray:
    """One pi (18,) with base_parameters(pi) == beta (to rounding): every dynamic quantity of the model.

    pi1 = beta_D3, pi2 = beta_B3, pi4 = beta_D2, pi5 = beta_B2, pi7 = beta_A - beta_B3 - beta_B2,
    pi3 = pi6 = pi8 = pi9 = 0, pi10..pi18 as given. Not the physical parameters (those are not
    identifiable); it lets the closed form (which takes pi) evaluate a model given by its base parameters.
    """
    b = np.asarray(beta, dtype=float)
    if b.shape != (14,) or not np.all(np.isfinite(b)):
        raise ValueError(f"beta must be a finite vector of the 14 base parameters (BASE_NAMES), got shape {b.shape}")
    pi = np.zeros(18)
    pi[0], pi[1], pi[3], pi[4] = b[4], b[1], b[3], b[2]
    pi[6] = b[0] - b[1] - b[2]
    pi[9:] = b[5:]
    return pi


def base_regressor(theta, dtheta, ddtheta) -> np.ndarray:
    """Base regressor (..., 3, 14) with regressor(...) @ pi == base_regressor(...) @ base_parameters(pi).

    Columns from the regressor Y of eq. (16) (``y_.k`` its k-th column): beta_A: ``y_.7``, beta_B3: ``y_.2 - y_.7``,
    beta_B2: ``y_.5 - y_.7``, beta_D2: ``y_.4``, beta_D3: ``y_.1``, then ``y_.10``, ``y_.11``, ``y_.12`` and the
    friction ``y_.13`` .. ``y_.18``.
    """
    Y = regressor(theta, dtheta, ddtheta)
    c = lambda k: Y[..., k - 1]  # noqa: E731 - 1-based column, as in the paper
    cols = [c(7), c(2) - c(7), c(5) - c(7), c(4), c(1), c(10), c(11), c(12)] + [c(k) for k in range(13, 19)]
    return np.stack(cols, axis=-1)


#: Relative residual above which :func:`fit_base_parameters` rejects a model: the fit of exact torques is
#: exact to rounding (measured ~1e-16 of max |tau| on the URDF), a model outside the closed form's structure
#: (eq. 7-10) leaves a residual of the size of the missing terms.
FIT_RTOL = 1e-10


def fit_base_parameters(torque, n_states: int = 48, seed: int = 0) -> np.ndarray:
    """The 8 dynamic base parameters (BASE_NAMES[:8]) of a model given by its torque function.

    ``torque(theta, dtheta, ddtheta)`` returns the frictionless generalised forces on theta (3,) of one state,
    e.g. Pinocchio's rnea on the URDF (phantom_pin.model.PhantomModel.base_parameters). The torques are
    linear in beta (tau = base_regressor(...)[..., :8] @ beta, eq. 8-10), so beta is their least-squares fit
    at ``n_states`` fixed random states (theta uniform in [-pi, pi], rates and accelerations standard
    normal): exact to rounding when the model has the closed form's structure. Raises ValueError otherwise
    (residual above FIT_RTOL of the largest torque), naming the residual.
    """
    rng = np.random.default_rng(seed)
    th = rng.uniform(-np.pi, np.pi, (n_states, 3))
    dq, ddq = rng.normal(size=(2, n_states, 3))
    tau = np.array([np.asarray(torque(a, b, c), dtype=float) for a, b, c in zip(th, dq, ddq)])
    if tau.shape != (n_states, 3) or not np.all(np.isfinite(tau)):
        raise ValueError(f"torque must return finite (3,) vectors, got shape {tau.shape[1:]}")
    A = base_regressor(th, dq, ddq)[..., :8].reshape(-1, 8)
    beta = np.linalg.lstsq(A, tau.reshape(-1), rcond=None)[0]
    resid = float(np.abs(A @ beta - tau.reshape(-1)).max())
    scale = float(np.abs(tau).max())
    if resid > FIT_RTOL * scale:
        raise ValueError(f"the model's torques are not those of the closed form (eq. 7-10): least-squares residual "
                         f"{resid:.3e} N m against max |tau| {scale:.3e} N m (tolerance {FIT_RTOL:g} relative)")
    return beta


def numerical_rank(A, rtol: float = RANK_RTOL) -> tuple[int, np.ndarray]:
    """Rank of matrix A (n, m) by SVD: singular values above rtol * sigma_max; returns (rank, singular values)."""
    s = np.linalg.svd(np.asarray(A, dtype=float), compute_uv=False)
    return int(np.sum(s > rtol * s[0])), s


def regressor_ranks(n_states: int = 200, seed: int = 0, rtol: float = RANK_RTOL) -> dict[str, object]:
    """Ranks of Y_d, Y and the base regressor stacked over random states (theta uniform in [-pi, pi],
    rates and accelerations standard normal). Returns ranks and singular values (rank 8, 14, 14)."""
    rng = np.random.default_rng(seed)
    th = rng.uniform(-np.pi, np.pi, (n_states, 3))
    dq, ddq = rng.normal(size=(2, n_states, 3))
    Y = regressor(th, dq, ddq).reshape(-1, 18)
    Yb = base_regressor(th, dq, ddq).reshape(-1, 14)
    out: dict[str, object] = {}
    for name, A in (("Y_d", Y[:, :12]), ("Y", Y), ("Y_base", Yb)):
        out[f"rank_{name}"], out[f"sv_{name}"] = numerical_rank(A, rtol)
    return out


#: Table 2's base parameters in SI (names BASE_NAMES).
TABLE2_BASE: np.ndarray = base_parameters(PI)
TABLE2_BASE.setflags(write=False)
