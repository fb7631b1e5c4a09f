"""The toolkit's own kinds of error and warning, each under phantom_description.errors' PhantomError / PhantomWarning.

The description's kinds (ArgumentError, ArgumentTypeError, DeviceDataError, InertiaError, URDFError,
JointLimitError, URDFWarning, SaturationWarning) are in :mod:`phantom_description.errors`; docs/conventions.md
lists both sets. Each class keeps the built-in base it always had, so ``except ValueError`` still works.
"""

from __future__ import annotations

from phantom_description.errors import JointLimitError, PhantomError, PhantomWarning

__all__ = [
    "CheckFailed", "SimulationDiverged", "TrajectoryError", "TrajectoryLimitError", "TeleopError",
    "IdentificationDataError", "IdentificationError", "DeviceError", "SafetyStop", "CalibrationError",
    "JointLimitWarning", "FrictionWarning", "TimingWarning", "ModelMismatchWarning", "CommandNotFiniteWarning",
]


class CheckFailed(PhantomError):
    """A check ran and failed (the command line's exit code 1): a stale URDF, a validation beyond its tolerance."""


class SimulationDiverged(PhantomError, FloatingPointError, ValueError):
    """The state became non-finite: the step dt is too large for the dynamics (a FloatingPointError, and a
    ValueError like every bad-input error of the package)."""


class TrajectoryError(PhantomError, ValueError):
    """A pose or trajectory is malformed or leaves the device's joint limits."""


class TrajectoryLimitError(TrajectoryError, JointLimitError):
    """A pose or trajectory leaves the joint limits (both a TrajectoryError and the one JointLimitError)."""


class TeleopError(PhantomError, ValueError):
    """Bad argument or input file of the teleoperation loop (names the argument, the value, what is expected)."""


class IdentificationDataError(PhantomError, ValueError):
    """The identification data are malformed: shapes, non-finite values, times, sampling, length."""


class IdentificationError(PhantomError, ValueError):
    """The data are well formed but do not determine the parameters (too poorly excited)."""


class DeviceError(PhantomError, OSError):
    """A device or its driver failed: OpenHaptics' libHD not found or reporting an error (``code``, its name
    ``code_name`` and ``internal_code``: the ``HD_`` error of ``hdGetError``), a DAQ's read or write raising. An
    OSError, like every failure of the machine's I/O (the command line's exit code 2)."""

    def __init__(self, message: str, code: int | None = None, code_name: str | None = None,
                 internal_code: int | None = None) -> None:
        super().__init__(message)
        self.code, self.code_name, self.internal_code = code, code_name, internal_code


class SafetyStop(CheckFailed):
    """The servo loop stopped itself before its end, torques zeroed first (phantom_pin.hardware): a watchdog
    (velocity, workspace), the NaN guard or a device error. ``reason`` says which, ``time`` [s] when, ``record``
    holds the run up to the stop (a CheckFailed: the command line's exit code 1)."""

    def __init__(self, message: str, reason: str = "", time: float | None = None, record=None) -> None:
        super().__init__(message)
        self.reason, self.time, self.record = reason, time, record


class CalibrationError(PhantomError, ValueError):
    """Calibration data that do not determine the device's convention: too little motion, non-finite samples,
    sign combinations the data cannot tell apart (phantom_pin.hardware.calibration)."""


class JointLimitWarning(PhantomWarning):
    """theta outside the joint limits (the model's policy ``limits="warn"``)."""


class FrictionWarning(PhantomWarning):
    """A joint speed lies outside the range in which the identified friction (eq. 11) is dissipative."""


class TimingWarning(PhantomWarning):
    """A real-time servo loop overran: some periods lasted more than 1.5 times the nominal period."""


class CommandNotFiniteWarning(PhantomWarning):
    """A controller commanded a NaN or infinite torque: the saturation applied zero torque on that joint instead
    (phantom_pin.control.Saturation: never a NaN to a motor), and recorded it (``nonfinite``)."""
class ModelMismatchWarning(PhantomWarning):
    """An identification's residuals show structure its model cannot explain (phantom_pin.identification.diagnostics).

    Attributes: ``joint`` ('theta1', 'theta2', 'theta3', or None when no single joint's equation is at fault) and
    ``cause``, one of phantom_pin.identification.diagnostics.MISMATCH_CAUSES ("low-speed friction", "velocity",
    "position", "correlation", "noise floor"; docs/identification.md says what each means and what to do).
    """

    def __init__(self, message: str = "", *, joint: str | None = None, cause: str | None = None) -> None:
        super().__init__(message)
        self.joint, self.cause = joint, cause
