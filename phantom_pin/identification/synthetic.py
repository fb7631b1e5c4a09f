"""Data with a known truth: a perturbed, physically consistent Premium 1.5 driven along an excitation.

The proof of the identification (tests/test_identification.py, notebooks/07_identification.ipynb):

1. :func:`perturbed_device`: the perturbed device data set of phantom_pin.perturbation.perturbed_data
   (the URDF's bodies with every mass, COM offset and second moment scaled by an independent factor within
   +-``spread``, the lengths l1..l3 within +-2 %, each body kept physical), with friction that differs from
   Table 2's too: Coulomb pi13..15 scaled likewise, viscous pi16..18 positive (dissipative) with Table 2's
   magnitudes scaled likewise. Its truth pi (18,) is that data set's table (eq. 10 of the perturbed bodies).
   Options make its friction differ from eq. (11) (phantom_pin.identification.friction_models): ``breakaway``
   (the Stribeck curve: breakaway torque = ``breakaway`` x Coulomb, ``stribeck_velocity``, ``stribeck_shape``)
   and ``ripple`` (a torque periodic in the motor angle, amplitude ``ripple`` x the joint's continuous torque in
   the first harmonic and half that in the second, random phases).
2. :func:`measure`: the Pinocchio plant of that data set (its own URDF through the one generator,
   phantom_description.urdf_writer, and its own friction, smooth), simulated by phantom_pin.simulation.simulate
   with joint stops and motor saturation on, the controller sampled at ``rate`` with zero-order hold, seeing
   encoder counts (phantom_description.actuation: x4 quadrature on the motor) **floored like a counter**
   (theta_seen = q floor(theta / q): a counter zeroed on an edge at theta = 0 reads one count less as soon as
   an edge is not reached; ``counts="nearest"`` rounds instead, as the shared plant's quantiser does) and their
   backward difference; it tracks the excitation with Table 2's computed torque plus PD. Recorded: the
   quantised angles the controller saw and the applied torques plus white noise. Options: ``payload`` (a
   phantom_pin.identification.payload.Payload at the tool: the plant's URDF carries it as its tool_frame's
   inertial, and the controller's feedforward includes its torque) and ``mounting="upside-down"`` (the plant's
   URDF hangs base_link from a world frame rotated by pi about x, so Pinocchio's gravity points along +y of
   {s}; the feedforward's gravity is turned likewise).

So the plant (RNEA on the perturbed URDF, smooth friction, sampled control, perturbed lengths) is independent
of the model the identification fits (the closed-form regressor of eq. 16 with sgn friction).

3. :func:`write_csv`: a measurement as the identification CSV (``time,theta1,theta2,theta3,tau1,tau2,tau3``),
   so the command line can be tried without a device::

       python -m phantom_pin.identification.synthetic my_run.csv [--seed N] [--periods P] [--breakaway 1.5]
       phantom-description identify my_run.csv --out params.toml --torque-delay 0.0005
"""

from __future__ import annotations

import copy
import io
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from phantom_description.actuation import load_actuation
from phantom_description.device_data import DeviceData

from ..base_parameters import base_parameters
from ..closed_form import PI, inverse_dynamics
from .excitation import FourierExcitation
from .friction_models import DeviceFriction
from .payload import Payload, check_mounting, gravity_sign

__all__ = ["Device", "Measurement", "perturbed_device", "measure", "write_csv", "main", "DEFAULT_TORQUE_NOISE",
           "COUNTS", "plant_urdf"]

#: How the recorded encoder counts are formed from the angle: "floor" (a counter) or "nearest".
COUNTS = ("floor", "nearest")

#: Default torque noise, standard deviation as a fraction of each joint's continuous torque limit (0.5 %:
#: 1.9, 1.6, 1.6 mN m at the joints, 0.14 mN m or 6 mA of motor current at the motors, kt = 23.4 mN m/A),
#: the size of a few steps of a 12-bit current command plus amplifier noise.
DEFAULT_TORQUE_NOISE = 0.005


@dataclass(frozen=True)
class Device:
    """A device with a known truth: its data set (bodies, lengths, friction in its Table 2), pi (18,), beta (14,),
    and ``friction``, its plant's friction law (a friction_models.DeviceFriction; its Coulomb and viscous values
    are pi13..pi18; a breakaway above Coulomb or a ripple make it differ from eq. 11)."""

    data: DeviceData
    pi: np.ndarray
    base: np.ndarray
    friction: DeviceFriction | None = None

    @property
    def in_model(self) -> bool:
        """True if the plant's friction is eq. (11) (smooth): no Stribeck effect, no ripple."""
        f = self.friction
        return f is None or (np.all(f.breakaway == f.coulomb) and not np.any(f.ripple_cos) and not np.any(f.ripple_sin))


@dataclass(frozen=True)
class Measurement:
    """Sampled data: ``times`` (n,) [s], ``theta`` (n, 3) quantised [rad], ``tau`` (n, 3) noisy [N m], and
    the truth behind them (``theta_true``, ``dtheta_true``, ``tau_applied``)."""

    times: np.ndarray
    theta: np.ndarray
    tau: np.ndarray
    theta_true: np.ndarray
    dtheta_true: np.ndarray
    tau_applied: np.ndarray


def perturbed_device(seed: int = 0, spread: float = 0.15, data: DeviceData | None = None, *,
                     breakaway: float = 1.0, stribeck_velocity: float = 0.3, stribeck_shape: float = 2.0,
                     ripple: float = 0.0) -> Device:
    """A physically consistent device near Table 2 (module docstring); deterministic for a ``seed``.

    ``breakaway`` F_s / F_c (>= 1; 1: no Stribeck effect), ``stribeck_velocity`` [rad/s], ``stribeck_shape``
    delta of the Stribeck curve; ``ripple``: amplitude of the motor-angle ripple as a fraction of each joint's
    continuous torque (0: none). The rigid bodies and pi13..pi18 do not depend on these options.
    """
    from phantom_description.checks import as_nonnegative_float, as_positive_float

    from ..perturbation import Tolerances, perturbed_data

    ratio_s = as_positive_float(breakaway, "breakaway")
    if ratio_s < 1.0:
        raise ValueError(f"breakaway must be >= 1 (the breakaway torque as a multiple of Coulomb's), got {breakaway!r}")
    as_positive_float(stribeck_velocity, "stribeck_velocity", "rad/s")
    as_positive_float(stribeck_shape, "stribeck_shape")
    amp = as_nonnegative_float(ripple, "ripple", maximum=0.5)
    tol = Tolerances(mass=spread, com=spread, second_moments=spread)
    pdata = perturbed_data(data, seed, tol)
    rng = np.random.default_rng([seed, 16])
    raw = copy.deepcopy(pdata.raw)
    scale = float(raw["table2"]["printed_scale"])
    printed = list(raw["table2"]["printed"])
    coulomb = PI[12:15] * (1.0 + rng.uniform(-spread, spread, 3))
    viscous = np.abs(PI[15:18]) * (1.0 + rng.uniform(-spread, spread, 3))
    printed[12:18] = [float(v / scale) for v in np.concatenate([coulomb, viscous])]
    raw["table2"]["printed"] = printed
    device = DeviceData(raw, None)
    act = load_actuation(device)
    phase = np.random.default_rng([seed, 26]).uniform(0.0, 2.0 * np.pi, (3, 2))
    a = amp * np.asarray(act.torque_limit("continuous"))[:, None] * np.array([1.0, 0.5])
    law = DeviceFriction(coulomb, viscous, breakaway=ratio_s * coulomb, stribeck_velocity=stribeck_velocity,
                         stribeck_shape=stribeck_shape, ripple_cos=a * np.cos(phase), ripple_sin=a * np.sin(phase),
                         ratio=act.ratio)
    pi = device.pi_table2
    return Device(device, pi, base_parameters(pi), law)


def plant_urdf(device: Device, payload: Payload | None = None, mounting: str = "upright") -> str:
    """The URDF text of ``device``'s plant: its own URDF (the one generator), with ``payload`` as the inertial of
    the tool_frame link and, upside down, base_link fixed below a ``world`` link rotated by pi about x."""
    import re

    from phantom_description.urdf_writer import generate_urdf

    text = generate_urdf(device.data, inertials_note="a perturbed device (identification proof)")
    if payload is not None:
        block = re.search(r'<link name="tool_frame">.*?</link>', text, re.S)
        if block is None:
            raise ValueError("the generated URDF has no tool_frame link to carry the payload")
        text = text.replace(block.group(0), f'<link name="tool_frame">\n    {payload.urdf_inertial()}\n  </link>')
    if check_mounting(mounting) == "upside-down":
        mount = ('<link name="world"/>\n  <joint name="world_mount" type="fixed">\n    <parent link="world"/>\n'
                 '    <child link="base_link"/>\n    <origin xyz="0 0 0" rpy="3.141592653589793 0 0"/>\n  </joint>\n  ')
        i = text.index("<link ")
        text = text[:i] + mount + text[i:]
    return text


def measure(device: Device, excitation: FourierExcitation, periods: float = 2.0, rate: float = 1000.0,
            torque_noise: float = DEFAULT_TORQUE_NOISE, kp=(4.0, 4.0, 2.0), kd=(0.12, 0.12, 0.06),
            seed: int = 1, *, counts: str = "floor", payload: Payload | None = None,
            mounting: str = "upright") -> Measurement:
    """Drive ``device`` along ``excitation`` for ``periods`` periods, controller at ``rate`` [Hz] (module docstring).

    ``torque_noise``: standard deviation as a fraction of each joint's continuous torque limit. ``kp`` [N m/rad],
    ``kd`` [N m s/rad]: the PD gains on top of Table 2's computed torque. ``counts``: "floor" (a counter, default)
    or "nearest". ``payload``, ``mounting``: the set-up (module docstring). Raises if the run touches a stop,
    saturates a motor or leaves friction's dissipative range (each would spoil the known truth).
    """
    from ..model import load
    from ..simulation import simulate

    if counts not in COUNTS:
        raise ValueError(f"counts must be one of {COUNTS}, got {counts!r}")
    if payload is not None and not isinstance(payload, Payload):
        raise TypeError(f"payload must be a phantom_pin.identification.payload.Payload, got {type(payload).__name__}")
    sign = gravity_sign(mounting)
    rng = np.random.default_rng(seed)
    kp, kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
    q = np.asarray(load_actuation(device.data).encoder_quantum)
    pi_ff = PI.copy()
    pi_ff[10:12] *= sign  # the feedforward's gravity, turned with the mounting
    g = device.data.g

    def quantise(theta):
        return (np.floor(theta / q) if counts == "floor" else np.sign(theta) * np.floor(np.abs(theta) / q + 0.5)) * q

    last = [None]

    def controller(t, th_true, _dth_true):
        # called once per sample (zero-order hold), in order: counts of the true angle and their backward difference
        th = quantise(th_true)
        dth = np.zeros(3) if last[0] is None else (th - last[0]) * rate
        last[0] = th
        r, dr, ddr = excitation(np.array([t]))
        ff = inverse_dynamics(r[0], dr[0], ddr[0], pi_ff)
        if payload is not None:
            ff = ff + payload.torque(r[0], dr[0], ddr[0], mounting, g)
        return ff + kp * (r[0] - th) + kd * (dr[0] - dth)

    friction = "smooth" if device.in_model else device.friction
    with tempfile.TemporaryDirectory() as folder, warnings.catch_warnings():
        path = Path(folder) / "perturbed_device.urdf"
        path.write_text(plant_urdf(device, payload, mounting), encoding="utf-8")
        model = load(path, limits="warn", data=device.data)
        warnings.simplefilter("error")  # a stop, a saturation or friction out of range would spoil the proof
        res = simulate(model, excitation.offset, np.zeros(3), periods * excitation.period, 1.0 / rate,
                       tau=controller, friction=friction, zero_order_hold=True)
    if np.any(res.stop_torque != 0.0) or np.any(res.saturated):
        raise RuntimeError("the excitation touched a joint stop or saturated a motor")
    sigma = torque_noise * load_actuation(device.data).torque_limit("continuous")
    tau = res.tau + sigma * rng.standard_normal(res.tau.shape)
    return Measurement(res.times, quantise(res.theta), tau, res.theta, res.dtheta, res.tau)


def write_csv(measurement: Measurement, path: str | os.PathLike) -> Path:
    """Write ``measurement`` (recorded angles and noisy torques) as the identification CSV, atomically.

    Columns :data:`phantom_pin.identification.files.CSV_COLUMNS`; every number with 17 significant digits, so
    :func:`~phantom_pin.identification.files.load_identification_csv` reads back the same doubles.
    """
    from phantom_description.files import atomic_write_text

    from .files import CSV_COLUMNS

    if not isinstance(measurement, Measurement):
        raise TypeError(f"measurement must be a synthetic.Measurement, got {type(measurement).__name__}")
    rows = np.column_stack([measurement.times, measurement.theta, measurement.tau])
    buf = io.StringIO()
    np.savetxt(buf, rows, delimiter=",", header=",".join(CSV_COLUMNS), comments="", fmt="%.17g")
    return atomic_write_text(path, buf.getvalue())


def main(argv: list[str] | None = None) -> int:
    """``python -m phantom_pin.identification.synthetic FILE.csv [--seed N] [--periods P] [--breakaway R]
    [--stribeck-velocity V] [--ripple A] [--mounting upside-down]``: a simulated run.

    The proof's excitation (period 4 s, 8 harmonics) on the perturbed device of ``--seed`` (with the Stribeck curve
    and the ripple of :func:`perturbed_device` if asked), logged at 1 kHz with zero-order hold (identify it with
    ``--torque-delay 0.0005``, and ``--mounting`` as recorded). Exit 2 with one line for bad arguments.
    """
    import argparse
    import sys

    from .excitation import design_excitation
    from .payload import MOUNTINGS

    parser = argparse.ArgumentParser(prog="python -m phantom_pin.identification.synthetic",
                                     description="write a simulated identification run of a perturbed Premium 1.5")
    parser.add_argument("csv", help="CSV file to write: time,theta1,theta2,theta3,tau1,tau2,tau3")
    parser.add_argument("--seed", type=int, default=0, help="which perturbed device (default: %(default)s)")
    parser.add_argument("--periods", type=float, default=4.0, help="excitation periods of 4 s (default: %(default)s)")
    parser.add_argument("--breakaway", type=float, default=1.0,
                        help="breakaway torque / Coulomb friction of the device (Stribeck curve; default 1: none)")
    parser.add_argument("--stribeck-velocity", type=float, default=0.3, help="Stribeck velocity [rad/s] (default 0.3)")
    parser.add_argument("--ripple", type=float, default=0.0,
                        help="ripple in the motor angle, fraction of the continuous torque (default 0: none)")
    parser.add_argument("--mounting", choices=MOUNTINGS, default="upright", help="how the device is mounted")
    args = parser.parse_args(argv)
    try:
        if not 0.0 < args.periods <= 100.0:
            raise ValueError(f"--periods must be in (0, 100] (4 s each), got {args.periods!r}")
        device = perturbed_device(seed=args.seed, breakaway=args.breakaway, stribeck_velocity=args.stribeck_velocity,
                                  ripple=args.ripple)
        design = design_excitation(period=4.0, harmonics=8, starts=1, seed=0)
        meas = measure(device, design.excitation, periods=args.periods, seed=1, mounting=args.mounting)
        out = write_csv(meas, args.csv)
    except (ValueError, TypeError, OSError) as e:
        print(f"{parser.prog}: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    what = ([f"breakaway {args.breakaway:g} x Coulomb"] if args.breakaway != 1.0 else []) + (
        [f"ripple {args.ripple:g}"] if args.ripple else []) + (["upside down"] if args.mounting != "upright" else [])
    print(f"wrote {out}: {meas.times.size} samples ({meas.times[-1]:.1f} s at 1 kHz) of perturbed device {args.seed}"
          + (f" ({', '.join(what)})" if what else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
