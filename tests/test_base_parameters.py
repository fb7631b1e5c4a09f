"""phantom_pin.base_parameters: ranks of the regressor and the identifiable combinations of pi."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from phantom_pin import base_parameters as bp
from phantom_pin import closed_form as cf

RNG = np.random.default_rng(7)
TH = RNG.uniform(-np.pi, np.pi, (200, 3))
DQ, DDQ = RNG.normal(size=(2, 200, 3))
DOC = Path(__file__).resolve().parents[1] / "docs" / "parameters.md"


def test_ranks_with_a_clear_gap():
    """rank Y_d = 8, rank Y = 14, Y_base full column rank 14 (threshold RANK_RTOL = 1e-9 relative); the
    gap between kept and dropped singular values spans > 10 decades, so the threshold is not delicate."""
    r = bp.regressor_ranks()
    assert (r["rank_Y_d"], r["rank_Y"], r["rank_Y_base"]) == (8, 14, 14)
    for name, rank in (("Y_d", 8), ("Y", 14)):
        s = r[f"sv_{name}"] / r[f"sv_{name}"][0]
        assert s[rank - 1] > 1e-2 and s[rank] < 1e-13


def test_column_relations_hold_exactly():
    """The four relations between Y_d's columns hold symbolically (sympy, exact) and numerically (rounding)."""
    t2, t3 = sp.symbols("theta2 theta3", real=True)
    dq, ddq = sp.symbols("dtheta1:4", real=True), sp.symbols("ddtheta1:4", real=True)
    Y = sp.zeros(3, 12)
    for (i, k), v in cf._yd_entries(t2, t3, dq, ddq, sp.sin, sp.cos).items():
        Y[i - 1, k - 1] = v
    assert (Y * sp.Matrix(bp.COLUMN_RELATIONS.astype(int)).T).applyfunc(sp.simplify) == sp.zeros(3, 4)
    assert np.abs(cf.regressor_dynamic(TH, DQ, DDQ) @ bp.COLUMN_RELATIONS.T).max() < 1e-14


def test_base_matrix_kernel_is_the_column_relations():
    """K has rank 14 and its null space is spanned by the 4 relations: Y pi depends on pi only through K pi."""
    K = bp.BASE_MATRIX
    assert np.linalg.matrix_rank(K) == 14
    relations = np.hstack([bp.COLUMN_RELATIONS, np.zeros((4, 6))])
    np.testing.assert_array_equal(K @ relations.T, 0)


def test_base_regressor_reproduces_the_torques():
    """Y == Y_base K entrywise (each entry an integer combination: rounding only, 1e-15), so Y pi = Y_base beta."""
    Y, Yb = cf.regressor(TH, DQ, DDQ), bp.base_regressor(TH, DQ, DDQ)
    assert Yb.shape == (200, 3, 14)
    np.testing.assert_allclose(Y, Yb @ bp.BASE_MATRIX, rtol=0, atol=1e-15)
    for pi in (cf.PI, RNG.normal(size=18)):
        tau = cf.inverse_dynamics(TH, DQ, DDQ, pi)
        np.testing.assert_allclose(Yb @ bp.base_parameters(pi), tau, rtol=0, atol=1e-14 * np.abs(tau).max())


def test_unidentifiable_directions_change_nothing():
    """Moving Table 2 along a null direction changes 12-value pi but neither beta nor any torque."""
    relations = np.hstack([bp.COLUMN_RELATIONS, np.zeros((4, 6))])
    pi2 = cf.PI + 1e-4 * RNG.normal(size=4) @ relations
    np.testing.assert_allclose(bp.base_parameters(pi2), bp.TABLE2_BASE, rtol=0, atol=1e-18)
    t1, t2 = cf.inverse_dynamics(TH, DQ, DDQ, cf.PI), cf.inverse_dynamics(TH, DQ, DDQ, pi2)
    np.testing.assert_allclose(t1, t2, rtol=0, atol=1e-15)


def test_names_definitions_and_table2_values():
    assert len(bp.BASE_NAMES) == 14 and set(bp.BASE_DEFINITIONS) == set(bp.BASE_NAMES)
    p = cf.PI
    expected = [p[1] + p[2] + p[4] + p[5] + p[6] + p[7] + p[8], p[1] - p[2] - p[8], p[4] - p[5] + p[7],
                p[3] + 2 * p[7], p[0] + 2 * p[8], *p[9:]]
    np.testing.assert_allclose(bp.TABLE2_BASE, expected, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(bp.base_parameters(), bp.TABLE2_BASE)
    # the mass matrix reads as documented in the base parameters
    th = TH[:10]
    beta = bp.TABLE2_BASE
    M11 = beta[0] + beta[2] * np.cos(2 * th[:, 1]) + beta[1] * np.cos(2 * th[:, 2]) + 2 * beta[5] * np.cos(th[:, 1]) * np.sin(th[:, 2])
    M = cf.mass_matrix(th)
    np.testing.assert_allclose(M[:, 0, 0], M11, rtol=1e-14)
    np.testing.assert_allclose(M[:, 1, 1], beta[3], rtol=1e-15)
    np.testing.assert_allclose(M[:, 2, 2], beta[4], rtol=1e-15)


def test_docs_table_matches_code():
    """docs/parameters.md lists Table 2's base values as the code computes them (x 1e-4, 4 decimals)."""
    text = DOC.read_text(encoding="utf-8")
    for name, value in zip(bp.BASE_NAMES, bp.TABLE2_BASE):
        row = re.search(rf"^\| `{name}` \|[^|]*\| *([-0-9.]+) *\|", text, flags=re.M)
        assert row, f"{name} missing from docs/parameters.md"
        assert row.group(1) == f"{value * 1e4:.4f}", name


@pytest.mark.parametrize("bad", [np.zeros(12), np.zeros((2, 18)), np.r_[np.zeros(17), np.inf]])
def test_bad_pi(bad):
    with pytest.raises(ValueError, match="pi"):
        bp.base_parameters(bad)


def test_bad_states():
    with pytest.raises(ValueError, match="ddtheta"):
        bp.base_regressor(np.zeros(3), np.zeros(3), np.zeros(2))


def test_same_identifiable_space_as_phantom_description_inertia():
    """phantom_description.inertia.base_combinations uses another (physical) basis of the same 8 combinations:
    an invertible 8 x 8 map takes our dynamic beta to theirs, exactly (residual at rounding, 1e-15)."""
    from phantom_description.inertia import base_combinations

    P = RNG.normal(size=(40, 18))
    ours = np.array([bp.base_parameters(p)[:8] for p in P])
    theirs = base_combinations(P[:, :12])
    T, *_ = np.linalg.lstsq(ours, theirs, rcond=None)
    np.testing.assert_allclose(ours @ T, theirs, rtol=0, atol=1e-13)
    assert np.linalg.matrix_rank(T) == 8
