"""The paper's regressor (eq. 8-10) proven from first principles: the Lagrangian of Cavusoglu's five segments.

Segments (paper names; docs/conventions.md for frames), in the turret's vertical plane with
u2 = (cos t2, sin t2), u3 = (sin t3, -cos t3) as (radial, height):
  a  forearm       orientation t3, pivot E = l1 u2, COM E + l2/2 u3, inertia diag(Ia) about its COM
  b  parallel link orientation t2, pivot D = l3 u3, COM D + l1/2 u2, inertia diag(Ib) about its COM
  cd upper arm     orientation t2, fixed pivot O, COM -l4 u2, inertia diag(Icd) about O
  ef rear link     orientation t3, fixed pivot O, COM -l5 u3, inertia diag(Ief) about O
  g  turret        Igyy about the vertical
Each link's attitude is R = Ry(theta1) Rx(-angle) (turret about vertical y, then the link about the
horizontal shoulder axis; at theta = 0 body axes are x lateral, y up, z forward). KE = 1/2 m v.v + 1/2 w.I w
(w in body axes; for cd, ef about the fixed point O), PE = g m y. Euler-Lagrange gives tau exactly.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from phantom_description.device_data import load_device_data
from phantom_pin import closed_form as cf

t1, t2, t3 = q = sp.symbols("theta1:4", real=True)
dq = sp.symbols("dtheta1:4", real=True)
ddq = sp.symbols("ddtheta1:4", real=True)
l1, l2, l3, l4, l5, g = sp.symbols("l1:6 g", positive=True)
ma, mb, mcd, mef = sp.symbols("m_a m_b m_cd m_ef", positive=True)
Ia = sp.symbols("I_axx I_ayy I_azz", positive=True)
Ib = sp.symbols("I_bxx I_byy I_bzz", positive=True)
Icd = sp.symbols("I_cdxx I_cdyy I_cdzz", positive=True)
Ief = sp.symbols("I_efxx I_efyy I_efzz", positive=True)
Igyy = sp.Symbol("I_gyy", positive=True)
PHYS = (ma, mb, mcd, mef, *Ia, *Ib, *Icd, *Ief, Igyy)

# eq. (10a)-(10l) as printed
PI10 = [
    Ia[0] + Ief[0], (Ia[1] + Ief[1]) / 2, (Ia[2] + Ief[2]) / 2,
    Ib[0] + Icd[0], (Ib[1] + Icd[1]) / 2, (Ib[2] + Icd[2]) / 2,
    Igyy,
    ma * l1**2 / 2 + mb * l1**2 / 8,
    ma * l2**2 / 8 + mb * l3**2 / 2,
    ma * l1 * l2 / 2 + mb * l1 * l3 / 2,
    ma * g * l1 + mb * g * l1 / 2 - mcd * g * l4,
    ma * g * l2 / 2 + mb * g * l3 - mef * g * l5,
]


def _rx(a):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(a), -sp.sin(a)], [0, sp.sin(a), sp.cos(a)]])


def _ry(a):
    return sp.Matrix([[sp.cos(a), 0, sp.sin(a)], [0, 1, 0], [-sp.sin(a), 0, sp.cos(a)]])


def _ddt(expr):
    """Total time derivative of an expression in (q, dq)."""
    return sum(sp.diff(expr, q[i]) * dq[i] + sp.diff(expr, dq[i]) * ddq[i] for i in range(3))


def _is_zero(expr) -> bool:
    """Exact test that a trigonometric polynomial vanishes identically: in exponentials its Fourier
    coefficients must cancel term by term."""
    e = sp.expand(sp.powsimp(sp.expand(sp.sympify(expr).rewrite(sp.exp))))
    return e == 0


@pytest.fixture(scope="module")
def lagrangian():
    start = time.perf_counter()
    Ry = _ry(t1)
    R2, R3 = Ry * _rx(-t2), Ry * _rx(-t3)  # attitudes of the theta2 links (b, cd) and theta3 links (a, ef)
    ey, ez = sp.eye(3)[:, 1], sp.eye(3)[:, 2]
    # sanity of the geometry: u2 and u3 in the turret plane
    assert sp.simplify((R2 * ez).subs(t1, 0) - sp.Matrix([0, sp.sin(t2), sp.cos(t2)])) == sp.zeros(3, 1)
    assert sp.simplify((R3 * -ey).subs(t1, 0) - sp.Matrix([0, -sp.cos(t3), sp.sin(t3)])) == sp.zeros(3, 1)
    u2, u3 = R2 * ez, R3 * -ey

    def omega_body(R):
        Rdot = sum((sp.diff(R, q[i]) * dq[i] for i in range(3)), sp.zeros(3, 3))
        W = sp.simplify(R.T * Rdot)
        return sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])

    def vel(p):
        return sum((sp.diff(p, q[i]) * dq[i] for i in range(3)), sp.zeros(3, 1))

    def rot_ke(R, inertia):
        w = omega_body(R)
        return sum(inertia[i] * w[i] ** 2 for i in range(3)) / 2

    com = {
        "a": l1 * u2 + l2 / 2 * u3,
        "b": l3 * u3 + l1 / 2 * u2,
        "cd": -l4 * u2,
        "ef": -l5 * u3,
    }
    KE = (ma * vel(com["a"]).dot(vel(com["a"])) / 2 + rot_ke(R3, Ia)
          + mb * vel(com["b"]).dot(vel(com["b"])) / 2 + rot_ke(R2, Ib)
          + rot_ke(R2, Icd) + rot_ke(R3, Ief) + Igyy * dq[0] ** 2 / 2)
    PE = g * (ma * com["a"][1] + mb * com["b"][1] + mcd * com["cd"][1] + mef * com["ef"][1])
    KE, PE = sp.expand(sp.simplify(KE)), sp.simplify(PE)
    L = KE - PE
    tau = [sp.expand(_ddt(sp.diff(L, dq[i])) - sp.diff(L, q[i])) for i in range(3)]
    M = sp.Matrix(3, 3, lambda i, j: sp.diff(KE, dq[i], dq[j]))
    return {"tau": tau, "KE": KE, "PE": PE, "M": M, "seconds": time.perf_counter() - start}


def _code_regressor() -> sp.Matrix:
    Y = sp.zeros(3, 12)
    for (i, k), v in cf._yd_entries(t2, t3, dq, ddq, sp.sin, sp.cos).items():
        Y[i - 1, k - 1] = v
    return Y


# eq. (9a)-(9c) exactly as printed, keyed by the printed label; "ddtheta" is the printed y31 (no index).
DDTHETA_PRINTED = sp.Symbol("ddtheta_printed")
S2, C2, S3, C3 = sp.sin(2 * t2), sp.cos(2 * t2), sp.sin(2 * t3), sp.cos(2 * t3)
PRINTED = {
    "y12": (1 + C3) * ddq[0] - 2 * S3 * dq[0] * dq[2],
    "y13": (1 - C3) * ddq[0] + 2 * S3 * dq[0] * dq[2],
    "y15": (1 + C2) * ddq[0] - 2 * S2 * dq[0] * dq[1],
    "y16": (1 - C2) * ddq[0] + 2 * S2 * dq[0] * dq[1],
    "y17": ddq[0],
    "y18": (1 + C2) * ddq[0] - 2 * S2 * dq[0] * dq[1],
    "y19": (1 - C3) * ddq[0] + 2 * S3 * dq[0] * dq[2],
    "y10": 2 * sp.cos(t2) * sp.sin(t3) * ddq[0] - 2 * sp.sin(t2) * sp.sin(t3) * dq[0] * dq[1]
    + 2 * sp.cos(t2) * sp.cos(t3) * dq[0] * dq[2],
    "y24": ddq[1],
    "y25": S2 * dq[0] ** 2,
    "y26": -S2 * dq[0] ** 2,
    "y28": 2 * ddq[1] + S2 * dq[0] ** 2,
    "y210": -sp.sin(t2 - t3) * ddq[2] + sp.sin(t2) * sp.sin(t3) * dq[0] ** 2 + sp.cos(t2 - t3) * dq[2] ** 2,
    "y211": sp.cos(t2),
    "y31": DDTHETA_PRINTED,
    "y32": S3 * dq[0] ** 2,
    "y33": -S3 * dq[0] ** 2,
    "y39": 2 * ddq[2] - S3 * dq[0] ** 2,
    "y310": -sp.sin(t2 - t3) * ddq[1] - sp.cos(t2) * sp.cos(t3) * dq[0] ** 2 + sp.cos(t2 - t3) * dq[1] ** 2,
    "y312": sp.sin(t3),
}


def _label_position(label: str) -> tuple[int, int]:
    """(row, column) of a printed label y<row><column>, 1-based."""
    return int(label[1]), int(label[2:])


def test_lagrangian_equals_code_regressor_exactly(lagrangian):
    """tau from Euler-Lagrange minus Y_d(code) pi(10a-10l) simplifies to zero, row by row (exact, sympy)."""
    Y = _code_regressor()
    pi = sp.Matrix(PI10)
    for i in range(3):
        assert _is_zero(lagrangian["tau"][i] - (Y[i, :] * pi)[0]), f"row {i + 1}"
    print(f"symbolic Lagrangian derived in {lagrangian['seconds']:.1f} s")


def test_pi_definitions_are_independent():
    """The 12 polynomials (10a)-(10l) in the segment parameters and lengths are linearly independent (their
    coefficient matrix over monomials has rank 12), so tau = Y_d pi, an identity in those parameters, fixes
    every y_ik uniquely: a printed entry that differs from the proven one is wrong, not another form."""
    gens = (*PHYS, l1, l2, l3, l4, l5, g)
    polys = [sp.Poly(p, *gens).as_dict() for p in PI10]
    monomials = sorted({m for d in polys for m in d})
    A = sp.Matrix([[d.get(m, 0) for m in monomials] for d in polys])
    assert A.rank() == 12


def test_printed_regressor_term_by_term():
    """Compare the printed (9a)-(9c) with the proven regressor: exactly E3 (label y10), E4 (y31), E5 (y310)."""
    Y = _code_regressor()
    positions = {lab: _label_position(lab) for lab in PRINTED}
    # E3: every label is y<row><col> with col in 1..12 except "y10" (column 0 does not exist) ...
    invalid = sorted(lab for lab, (i, k) in positions.items() if not 1 <= k <= 12)
    assert invalid == ["y10"]
    # ... and its expression is the proven y110, the one row-1 entry otherwise missing
    assert _is_zero(PRINTED["y10"] - Y[0, 9])
    positions["y10"] = (1, 10)
    assert len(set(positions.values())) == len(positions)
    # the printed zero pattern is right: no proven entry is missing from the printed list
    nonzero = {(i + 1, k + 1) for i in range(3) for k in range(12) if Y[i, k] != 0}
    assert nonzero == set(positions.values())
    wrong = {lab: sp.simplify(Y[i - 1, k - 1] - PRINTED[lab]) for lab, (i, k) in positions.items()
             if not _is_zero(Y[i - 1, k - 1] - PRINTED[lab])}
    assert set(wrong) == {"y31", "y310"}
    # E4: y31 printed "ddtheta" (index lost) must be ddtheta3
    assert sp.simplify(wrong["y31"] - (ddq[2] - DDTHETA_PRINTED)) == 0
    # E5: the dtheta2^2 term of y310 is -cos(t2 - t3) dtheta2^2, printed +
    assert sp.simplify(wrong["y310"] + 2 * sp.cos(t2 - t3) * dq[1] ** 2) == 0


def test_printed_y310_breaks_the_lagrangian(lagrangian):
    """With the printed y310, tau3 misses exactly 2 pi10 cos(t2 - t3) dtheta2^2 (a centrifugal torque)."""
    Y = _code_regressor()
    Y[2, 9] = PRINTED["y310"]
    residual = lagrangian["tau"][2] - (Y[2, :] * sp.Matrix(PI10))[0]
    assert _is_zero(residual + 2 * PI10[9] * sp.cos(t2 - t3) * dq[1] ** 2)


def _prior_pi_and_values():
    """Cavusoglu's segment parameters (data file) as a substitution, and their pi by (10a)-(10l) in SI."""
    d = load_device_data()
    L = d.lengths("default")
    vals = {l1: L["l1"], l2: L["l2"], l3: L["l3"], l4: L["l4"], l5: L["l5"], g: d.g, Igyy: d.turret_prior[1]}
    for name, m, inertia in (("a", ma, Ia), ("b", mb, Ib), ("cd", mcd, Icd), ("ef", mef, Ief)):
        mass, I, _about = d.prior_segment(name)
        vals[m] = mass
        vals.update(dict(zip(inertia, I)))
    pi = np.array([float(p.subs(vals)) for p in PI10] + [0.0] * 6)
    return vals, pi


def test_code_mass_and_coriolis_match_lagrangian_numerically(lagrangian):
    """mass_matrix and coriolis_matrix (closed form in pi) equal the Hessian of the Lagrangian's KE and its
    Christoffel symbols, at random states with Cavusoglu's parameters (1e-15 relative: rounding only)."""
    vals, pi = _prior_pi_and_values()
    M = lagrangian["M"].subs(vals)
    C = sp.zeros(3, 3)
    for k in range(3):
        for j in range(3):
            C[k, j] = sum((sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k])) * dq[i] / 2
                          for i in range(3))
    fM, fC = sp.lambdify([q, dq], M, "numpy"), sp.lambdify([q, dq], C, "numpy")
    rng = np.random.default_rng(3)
    for th, w in zip(rng.uniform(-np.pi, np.pi, (20, 3)), rng.normal(size=(20, 3))):
        Mref, Cref = np.array(fM(th, w), float), np.array(fC(th, w), float)
        np.testing.assert_allclose(cf.mass_matrix(th, pi), Mref, rtol=0, atol=1e-15 * np.abs(Mref).max())
        np.testing.assert_allclose(cf.coriolis_matrix(th, w, pi), Cref, rtol=0, atol=1e-15 * np.abs(Mref).max())


def test_mdot_minus_2c_is_skew_symbolic():
    """Mdot - 2C is skew for the code's C (Christoffel form): checked exactly with the code's M in pi symbols."""
    p = sp.symbols("pi1:13")
    Y = _code_regressor()
    # M of Y_d pi: coefficients of ddtheta; C dq N from the rest; M is also the Hessian-free reading of tau
    tau = Y * sp.Matrix(p)
    M = sp.Matrix(3, 3, lambda i, j: sp.diff(tau[i], ddq[j]))
    C = sp.zeros(3, 3)
    for k in range(3):
        for j in range(3):
            C[k, j] = sum((sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k])) * dq[i] / 2
                          for i in range(3))
    # C dq + N equals the velocity/gravity part of Y_d pi (so this C belongs to the regressor's model) ...
    N = sp.Matrix([0, p[10] * sp.cos(t2), p[11] * sp.sin(t3)])
    rest = tau - M * sp.Matrix(ddq) - N
    for i in range(3):
        assert _is_zero(rest[i] - (C * sp.Matrix(dq))[i])
    # ... and Mdot - 2C is skew
    Mdot = M.applyfunc(_ddt)
    S = Mdot - 2 * C
    for i in range(3):
        for j in range(3):
            assert _is_zero(S[i, j] + S[j, i])


def test_mdot_minus_2c_is_skew_numerically():
    """Code's mass_matrix and coriolis_matrix at random states: Mdot (central difference, h = 1e-5, error
    ~h^2 |M'''| ~ 1e-13 relative) minus 2C is skew to 1e-9 of |M| |dq|."""
    rng = np.random.default_rng(4)
    th, w = rng.uniform(-np.pi, np.pi, (50, 3)), rng.normal(size=(50, 3))
    h = 1e-5
    Mdot = (cf.mass_matrix(th + h * w) - cf.mass_matrix(th - h * w)) / (2 * h)
    S = Mdot - 2 * cf.coriolis_matrix(th, w)
    scale = np.abs(cf.mass_matrix(th)).max() * np.abs(w).max()
    assert np.abs(S + np.swapaxes(S, -1, -2)).max() < 1e-9 * scale
    # and it is not trivially zero: C carries the velocity terms
    assert np.abs(S).max() > 1e-3 * scale


def _passive_energy_drift(printed_y310: bool) -> tuple[float, np.ndarray]:
    """Relative energy drift of a 2 s passive simulation (Table 2's pi, friction off), and the KE history."""
    pi = np.array(cf.PI, dtype=float)
    pi[12:] = 0.0

    def rhs(_t, x):
        th, w = x[:3], x[3:]
        f = -cf.coriolis_matrix(th, w, pi) @ w - cf.gravity(th, pi)
        if printed_y310:  # the printed sign of y310's dtheta2^2 term (errata E5)
            f[2] -= 2.0 * pi[9] * np.cos(th[1] - th[2]) * w[1] ** 2
        return np.concatenate([w, np.linalg.solve(cf.mass_matrix(th, pi), f)])

    x0 = np.array([0.3, 0.2, 0.1, 1.5, -2.0, 2.5])
    sol = solve_ivp(rhs, (0.0, 2.0), x0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=np.linspace(0.0, 2.0, 401))
    assert sol.success
    th, w = sol.y[:3].T, sol.y[3:].T
    ke = 0.5 * np.einsum("ni,nij,nj->n", w, cf.mass_matrix(th, pi), w)
    E = ke + pi[10] * np.sin(th[:, 1]) - pi[11] * np.cos(th[:, 2])
    return float(np.abs(E - E[0]).max() / ke.max()), ke


def test_energy_conserved_in_passive_simulation():
    """Forward dynamics ddtheta = M^-1 (-C dtheta - N) with Table 2's pi (friction off) conserves
    E = 1/2 dtheta' M dtheta + pi11 sin t2 - pi12 cos t3 (the potential whose gradient is N).
    DOP853 at rtol = atol = 1e-12 over 2 s: the accumulated error is ~1e-11 of the energy exchanged, so
    |E - E0| / max KE < 1e-8 leaves margin; the printed y310 (E5) drifts by ~10 % in the same run."""
    drift, ke = _passive_energy_drift(printed_y310=False)
    print(f"\nrelative energy drift over 2 s: {drift:.2e} (KE range {ke.min():.3e}..{ke.max():.3e} J)")
    assert ke.max() - ke.min() > 0.1 * ke.max()  # energy really is exchanged with gravity
    assert drift < 1e-8
    drift_printed, _ = _passive_energy_drift(printed_y310=True)
    print(f"with the printed y310: {drift_printed:.2e}")
    assert drift_printed > 1e-3
