"""The largest stable virtual wall and the Z-width of the Premium 1.5, by simulation at realistic contact.

The set-up (one case, :func:`run_case`; docs/control.md has the results and the theory beside them):

- a virtual wall through the tool point p0 = p(theta) whose outward unit normal is ``direction`` n (in {s});
- the tool starts there, on the wall, with dtheta0 = J_p(theta)^-1 (-impact_speed n), and the hand pushes with
  the constant tool force -push_force n from t = 0;
- the controller is gravity compensation plus the wall (phantom_pin.control.GravityCompensation +
  VirtualWall: stiffness K [N/m], damping B [N s/m] on the normal velocity, force only while penetrating),
  sampled at ``dt`` with zero-order hold and the backward-difference velocity of what it sees (quantised to the
  encoder's counts with ``encoder=True``); ``delay`` whole samples of computation delay: the command computed at
  sample k acts over [t_{k+delay}, t_{k+delay+1}) (phantom_pin.control.ComputationDelay; before t_delay the
  command of sample 0, i.e. the arm held as it arrived);
- the plant is the package's default plant (phantom_pin.simulation.simulate: joint stops, peak motor limit, Table
  2's dynamics) with the given ``friction`` (False, True, "smooth" or a phantom_pin.friction.Stiction, which is
  integrated by Moreau's midpoint scheme with 2 substeps; RK4 with one step per sample otherwise: both move a held
  torque as the continuous plant does, semi-implicit Euler would not);
- **stable** (:func:`criterion`) means the contact stays and its oscillation dies out: over the last 0.2 s of the
  1 s run (the tool is on the wall from t = 0, so first contact is t = 0) the tool stays in the wall (true
  penetration > 0 at every sample) and the peak-to-peak of the true penetration is below 10 um or below half of
  its value over 0.4-0.6 s. The true penetration is the plant's tool point's, -n . (p(theta_k) - p0), at the
  controller's samples. A diverged simulation is unstable.

:func:`max_stable_stiffness`: the largest stable K on a log grid of 25 points over [100 N/m, 200 kN/m], then
bisection of log K to 2 % between the largest stable grid point and the next (it returns the stable end; 0.0
if no grid point is stable, inf if 200 kN/m is). The bisection relies on the verdict being monotone in K between
those two grid points; :func:`stiffness_scan` returns the grid's verdicts so that this can be checked, and
tests/test_stability.py checks it. :func:`zwidth`: the stable (K, B) pairs by the same criterion.

Everything is built on :func:`run_case`, whose inputs and outputs are plain numbers and arrays; many cases run
as one batch of plants (:func:`run_cases`, phantom_pin.simulation.simulate_batch: the compiled plant of
phantom_pin.fast.plant when numba is installed, each case simulate's own run). Cost: one case is one second of
simulated time at 1 kHz, about 1-2 ms compiled (0.1-0.3 s on the Python path); max_stable_stiffness runs about 30
cases (its 25-point grid as one batch, then the bisection one case at a time), zwidth one batch of all its pairs
(docs/performance.md).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from phantom_description.checks import as_bool, as_nonnegative_float, as_positive_float
from phantom_description.errors import ArgumentError, ArgumentTypeError

from .control import ComputationDelay, GravityCompensation, VirtualWall
from .friction import Stiction
from .model import PhantomModel
from .simulation import MAX_BATCH_SAMPLES, simulate_batch
from .stability_theory import check_delay, check_friction, wall_axis

__all__ = [
    "max_stable_stiffness",
    "zwidth",
    "stiffness_scan",
    "StiffnessScan",
    "run_case",
    "run_cases",
    "criterion",
    "CaseVerdict",
    "stiffness_grid",
    "RUN_TIME",
    "STIFFNESS_RANGE",
    "GRID_POINTS",
    "BISECTION_TOLERANCE",
    "SETTLED_PEAK_TO_PEAK",
    "CONDITIONS",
]

#: Length of one run [s] after first contact (the tool starts on the wall: first contact is t = 0).
RUN_TIME = 1.0
#: Windows of the criterion [s]: the judged tail and the reference window.
TAIL = (0.8, 1.0)
REFERENCE = (0.4, 0.6)
#: A tail peak-to-peak below this [m] counts as settled whatever the reference.
SETTLED_PEAK_TO_PEAK = 10e-6
#: The tail's peak-to-peak must be below this fraction of the reference window's (else).
DECAY_RATIO = 0.5
#: The log grid of max_stable_stiffness [N/m] and its number of points; the bisection's relative tolerance.
STIFFNESS_RANGE = (100.0, 2e5)
GRID_POINTS = 25
BISECTION_TOLERANCE = 0.02
#: Plant steps per controller sample with stick-slip friction (Moreau's midpoint scheme; RK4 otherwise, one
#: step): the limit at theta = 0 along theta1's direction is the same bracket with 2 and 4 (docs/control.md).
STICTION_SUBSTEPS = 2
#: The keyword conditions of zwidth (and of max_stable_stiffness besides ``damping``), with their defaults.
CONDITIONS = {"impact_speed": 0.1, "push_force": 2.0, "dt": 1e-3, "delay": 0, "friction": "smooth", "encoder": True}


class CaseVerdict(NamedTuple):
    """The criterion's verdict on one case and its measures (module docstring), plain numbers.

    ``stable``; ``in_contact``: the true penetration stayed > 0 over the tail; ``min_depth``,
    ``peak_to_peak`` [m] over the tail; ``reference_peak_to_peak`` [m] over 0.4-0.6 s; ``max_depth`` [m] over
    the run; ``saturated``: fraction of samples at which a motor was clipped; ``diverged``: the simulation
    blew up (all measures NaN).
    """

    stable: bool
    in_contact: bool
    min_depth: float
    peak_to_peak: float
    reference_peak_to_peak: float
    max_depth: float
    saturated: float
    diverged: bool


def criterion(times, depth, saturated: float = 0.0) -> CaseVerdict:
    """The criterion of the module docstring on a record: ``times`` (n,) [s] from first contact, ``depth`` (n,)
    [m] the true penetration at those times (positive inside the wall); ``saturated`` passed through."""
    t = np.asarray(times, dtype=float)
    x = np.asarray(depth, dtype=float)
    if t.shape != x.shape or t.ndim != 1 or t.size < 2:
        raise ArgumentError(f"times and depth must be 1-D arrays of the same length >= 2, got {t.shape}, {x.shape}")
    if t[-1] < TAIL[1] - 1e-9:
        raise ArgumentError(f"the record must cover {TAIL[1]} s after first contact, it ends at t = {t[-1]:.6g} s")
    eps = 1e-9
    tail = x[(t >= TAIL[0] - eps) & (t <= TAIL[1] + eps)]
    ref = x[(t >= REFERENCE[0] - eps) & (t <= REFERENCE[1] + eps)]
    if not (np.all(np.isfinite(x))):
        return CaseVerdict(False, False, math.nan, math.nan, math.nan, math.nan, float(saturated), True)
    in_contact = bool(np.min(tail) > 0.0)
    p2p, p2p_ref = float(np.ptp(tail)), float(np.ptp(ref))
    settled = p2p < SETTLED_PEAK_TO_PEAK or p2p < DECAY_RATIO * p2p_ref
    return CaseVerdict(bool(in_contact and settled), in_contact, float(np.min(tail)), p2p, p2p_ref,
                       float(np.max(x)), float(saturated), False)


def _check_conditions(impact_speed, push_force, damping, dt, delay, friction, encoder):
    v = as_nonnegative_float(impact_speed, "impact_speed", unit="m/s")
    F = as_positive_float(push_force, "push_force", "N")  # the criterion needs sustained contact: a push
    B = as_nonnegative_float(damping, "damping", unit="N s/m")
    T = as_positive_float(dt, "dt", "s")
    steps = RUN_TIME / T
    if abs(steps - round(steps)) > 1e-9 * steps or round(steps) < 10:
        raise ArgumentError(f"dt = {dt!r} s must divide the {RUN_TIME} s run into at least 10 samples")
    return v, F, B, T, check_delay(delay), check_friction(friction), as_bool(encoder, "encoder")


def run_case(model: PhantomModel, theta, direction, stiffness: float, damping: float = 0.0, delay: int = 0,
             friction="smooth", encoder: bool = True, push_force: float = 2.0, impact_speed: float = 0.1,
             dt: float = 1e-3, *, plant: PhantomModel | None = None, method: str | None = None,
             substeps: int | None = None, engine: str = "auto") -> CaseVerdict:
    """One case of the module docstring's set-up with wall stiffness K [N/m] and damping B [N s/m]: the verdict.

    ``model`` is the controller's model and, unless ``plant`` is given (a plant that is not the model, e.g.
    phantom_pin.perturbation.load_perturbed), the plant too. theta (3,) [rad] within the limits; ``direction``
    (3,) unit, in {s}. The single case every other function of this module is built on (they run many at once:
    :func:`run_cases`). ``method`` and ``substeps`` of the plant's integration (phantom_pin.simulation.simulate): by
    default RK4 with one step per sample, or with a Stiction Moreau's midpoint scheme with :data:`STICTION_SUBSTEPS`
    (semi-implicit Euler would move the held torque's effect half a step earlier and hide most of the zero-order
    hold's destabilising lag). ``engine``: simulate's (the compiled plant, or ``"python"`` the reference path).
    """
    return run_cases(model, theta, direction, [(stiffness, damping)], delay, friction, encoder, push_force,
                     impact_speed, dt, plant=plant, method=method, substeps=substeps, engine=engine)[0]


def run_cases(model: PhantomModel, theta, direction, walls, delay: int = 0, friction="smooth", encoder: bool = True,
              push_force: float = 2.0, impact_speed: float = 0.1, dt: float = 1e-3, *,
              plant: PhantomModel | None = None, method: str | None = None, substeps: int | None = None,
              engine: str = "auto", num_threads: int = 1) -> list[CaseVerdict]:
    """:func:`run_case` for every wall (K [N/m], B [N s/m]) of ``walls`` (a sequence of pairs), the other conditions
    shared: the verdicts in order. The cases run as batches of phantom_pin.simulation.simulate_batch (each at most
    MAX_BATCH_SAMPLES samples; the compiled plant, ``num_threads`` threads), every case simulate's own run."""
    axis = wall_axis(model, theta, direction)
    pairs = [(as_nonnegative_float(K, "stiffness", unit="N/m"), as_nonnegative_float(B, "damping", unit="N s/m"))
             for K, B in _as_pairs(walls)]
    v, F, _, T, d, friction, encoder = _check_conditions(impact_speed, push_force, 0.0, dt, delay, friction,
                                                         encoder)
    pl = model if plant is None else plant
    if not isinstance(pl, PhantomModel):
        raise ArgumentTypeError(f"plant must be a PhantomModel or None, got {type(pl).__name__}")
    n, p0 = axis.normal, axis.point
    dtheta0 = np.linalg.solve(axis.jacobian, -v * n)
    if method is None:
        method = "moreau_midpoint" if isinstance(friction, Stiction) else "rk4"
    if substeps is None:
        substeps = STICTION_SUBSTEPS if isinstance(friction, Stiction) else 1
    steps = int(round(RUN_TIME / T))
    per_batch = max(1, MAX_BATCH_SAMPLES // (steps + 1))
    out: list[CaseVerdict] = []
    for start in range(0, len(pairs), per_batch):
        chunk = pairs[start:start + per_batch]
        laws = []
        for K, B in chunk:  # one controller per case: a delay holds a state
            law = GravityCompensation(model) + VirtualWall(model, p0, n, K, B)
            laws.append(ComputationDelay(law, d, T) if d else law)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # saturation and friction-range warnings are results here, not news
            res = simulate_batch(pl, axis.theta, dtheta0, steps * T, T, tau=laws, friction=friction, method=method,
                                 zero_order_hold=True, encoder=encoder, velocity_estimate="backward_difference",
                                 tool_force=-F * n, substeps=substeps, engine=engine, num_threads=num_threads)
        depth = -((res.tool_point - p0) @ n)  # (runs, n + 1): the true penetration at the samples
        for i in range(len(chunk)):
            if res.diverged[i]:
                out.append(CaseVerdict(False, False, math.nan, math.nan, math.nan, math.nan, math.nan, True))
            else:
                out.append(criterion(res.times, depth[i], float(np.mean(np.any(res.saturated[i], axis=1)))))
    return out


def _as_pairs(walls) -> list:
    try:
        pairs = [tuple(w) for w in walls]
    except TypeError:
        raise ArgumentTypeError(f"walls must be a sequence of (stiffness, damping) pairs, got {walls!r}") from None
    if not pairs or any(len(w) != 2 for w in pairs):
        raise ArgumentError(f"walls must be a non-empty sequence of (stiffness, damping) pairs, got {walls!r}")
    return pairs


def stiffness_grid() -> np.ndarray:
    """The log grid of :func:`max_stable_stiffness` [N/m]: 25 points over [100 N/m, 200 kN/m]."""
    return np.geomspace(*STIFFNESS_RANGE, GRID_POINTS)


@dataclass(frozen=True)
class StiffnessScan:
    """What :func:`max_stable_stiffness` saw: ``grid`` [N/m] and its ``verdicts`` (CaseVerdict each),
    ``bisection`` [(K, CaseVerdict)] in order, ``bracket`` (K_stable, K_unstable) [N/m] at the end (None when
    the answer is 0.0 or inf) and ``limit`` [N/m], the answer."""

    grid: np.ndarray
    verdicts: tuple
    bisection: tuple
    bracket: tuple | None
    limit: float

    @property
    def stable(self) -> np.ndarray:
        """The grid's verdicts as a bool array."""
        return np.array([v.stable for v in self.verdicts])

    @property
    def cases(self) -> int:
        """Number of simulated cases."""
        return len(self.verdicts) + len(self.bisection)


def stiffness_scan(model: PhantomModel, theta, direction, *, impact_speed: float = 0.1, push_force: float = 2.0,
                   damping: float = 0.0, dt: float = 1e-3, delay: int = 0, friction="smooth", encoder: bool = True,
                   plant: PhantomModel | None = None) -> StiffnessScan:
    """:func:`max_stable_stiffness` with everything it saw (:class:`StiffnessScan`); ``plant`` as in
    :func:`run_case`."""
    wall_axis(model, theta, direction)  # argument errors before any simulation
    _check_conditions(impact_speed, push_force, damping, dt, delay, friction, encoder)

    def cases(Ks):
        return run_cases(model, theta, direction, [(K, damping) for K in Ks], delay, friction, encoder, push_force,
                         impact_speed, dt, plant=plant)

    grid = stiffness_grid()
    verdicts = tuple(cases([float(K) for K in grid]))  # one batch of plants
    stable = [v.stable for v in verdicts]
    if stable[-1]:
        return StiffnessScan(grid, verdicts, (), None, math.inf)
    if not any(stable):
        return StiffnessScan(grid, verdicts, (), None, 0.0)
    i = max(j for j, s in enumerate(stable) if s)
    lo, hi = float(grid[i]), float(grid[i + 1])
    steps = []
    while hi / lo > 1.0 + BISECTION_TOLERANCE:
        mid = math.sqrt(lo * hi)
        v = cases([mid])[0]  # the bisection is sequential: one case at a time
        steps.append((mid, v))
        lo, hi = (mid, hi) if v.stable else (lo, mid)
    return StiffnessScan(grid, verdicts, tuple(steps), (lo, hi), lo)


def max_stable_stiffness(model: PhantomModel, theta, direction, *, impact_speed: float = 0.1,
                         push_force: float = 2.0, damping: float = 0.0, dt: float = 1e-3, delay: int = 0,
                         friction="smooth", encoder: bool = True) -> float:
    """The largest stable wall stiffness [N/m] at theta along ``direction`` (module docstring).

    ``theta`` (3,) [rad] within the limits; ``direction`` the wall's outward unit normal in {s}; the tool hits it
    at ``impact_speed`` [m/s] and the hand pushes ``push_force`` [N] (> 0: the criterion judges a sustained
    contact); ``damping`` B [N s/m] of the wall; ``dt`` [s] the controller's period; ``delay`` whole samples of
    computation delay; ``friction`` the plant's (False, True, 'smooth' or a Stiction); ``encoder``: the
    controller sees quantised angles. Log grid of 25 points over [100 N/m, 200 kN/m], bisection to 2 %; 0.0 if no
    grid point is stable, inf if 200 kN/m is. About 30 simulated seconds.
    """
    return stiffness_scan(model, theta, direction, impact_speed=impact_speed, push_force=push_force,
                          damping=damping, dt=dt, delay=delay, friction=friction, encoder=encoder).limit


def zwidth(model: PhantomModel, theta, direction, stiffness, damping, **conditions) -> np.ndarray:
    """Z-width: which (K, B) walls are stable by :func:`max_stable_stiffness`'s criterion, a bool array
    (len(stiffness), len(damping)). ``stiffness`` [N/m] and ``damping`` [N s/m] are 1-D sequences of
    non-negative values; ``conditions`` are ``impact_speed``, ``push_force``, ``dt``, ``delay``, ``friction``,
    ``encoder`` (defaults :data:`CONDITIONS`). One simulated case per pair."""
    unknown = sorted(set(conditions) - set(CONDITIONS))
    if unknown:
        raise ArgumentTypeError(f"zwidth got unknown condition(s) {unknown}; expected some of {sorted(CONDITIONS)}")
    cond = {**CONDITIONS, **conditions}
    Ks = _as_values(stiffness, "stiffness", "N/m")
    Bs = _as_values(damping, "damping", "N s/m")
    wall_axis(model, theta, direction)
    _check_conditions(cond["impact_speed"], cond["push_force"], 0.0, cond["dt"], cond["delay"], cond["friction"],
                      cond["encoder"])
    walls = [(float(K), float(B)) for K in Ks for B in Bs]  # one batch of plants (row-major: K, then B)
    verdicts = run_cases(model, theta, direction, walls, cond["delay"], cond["friction"], cond["encoder"],
                         cond["push_force"], cond["impact_speed"], cond["dt"])
    return np.array([v.stable for v in verdicts], dtype=bool).reshape(Ks.size, Bs.size)


def _as_values(x, name: str, unit: str) -> np.ndarray:
    if isinstance(x, (str, bytes)):
        raise ArgumentTypeError(f"{name} must be a 1-D sequence of numbers [{unit}], got {x!r}")
    a = np.asarray(x, dtype=float) if not np.isscalar(x) else None
    if a is None or a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)) or np.any(a < 0.0):
        raise ArgumentError(f"{name} must be a non-empty 1-D sequence of non-negative finite numbers [{unit}], got {x!r}")
    return a
