"""Dynamics toolkit of the PHANToM Premium 1.5, built on :mod:`phantom_description`.

:func:`load` gives the Pinocchio model in the paper's coordinates theta; the closed form, friction, the plant,
the controllers, the device, teleoperation, identification and the viewer build on it. The modules and what
each holds: the README's table of the layout; conventions, frames and every error: docs/conventions.md.
Public names are served on first use (the closed form needs only numpy; ``import phantom_pin`` loads no
Pinocchio), and ``dir(phantom_pin)`` lists them.
"""

from __future__ import annotations

from phantom_description.lazy import lazy_names

#: Public names by role, each with the module that holds it (imported when the name is first used).
_GROUPS: dict[str, dict[str, str]] = {
    "model": {"load": ".model", "PhantomModel": ".model", "FastModel": ".model"},
    "friction": {"JointFriction": ".friction", "load_friction": ".friction", "FRICTION_OPTIONS": ".friction",
                 "Stiction": ".friction"},
    "plant": {"simulate": ".simulation", "SimulationResult": ".simulation", "JointStops": ".simulation",
              "energy": ".simulation"},
    "control": {"Controller": ".control", "GravityCompensation": ".control", "FrictionCompensation": ".control",
                "VirtualWall": ".control", "Spring": ".control", "ComputedTorque": ".control",
                "MotorSaturation": ".control", "ComputationDelay": ".control", "ThermalLimit": ".thermal"},
    "device": {"Device": ".device", "counts_to_theta": ".device", "theta_to_counts": ".device",
               "current_to_torque": ".device", "torque_to_current": ".device", "VelocityEstimator": ".device",
               "ButterworthVelocityEstimator": ".device",
               "force_capability": ".capability", "HapticLoop": ".haptic_loop"},
    "teleoperation": {"run_teleoperation": ".teleoperation"},
    "stability": {"max_stable_stiffness": ".stability", "zwidth": ".stability"},
    "errors and warnings": {
        "PhantomError": "phantom_description.errors", "PhantomWarning": "phantom_description.errors",
        "JointLimitError": "phantom_description.errors", "SaturationWarning": "phantom_description.errors",
        "JointLimitWarning": ".errors", "FrictionWarning": ".errors", "SimulationDiverged": ".errors",
        "CommandNotFiniteWarning": ".errors",
    },
}
_LAZY = {name: module for group in _GROUPS.values() for name, module in group.items()}
__all__ = list(_LAZY)

__getattr__, __dir__ = lazy_names(__name__, _LAZY)
