"""The one interface of the servo loop's backends: the plant, OpenHaptics, a DAQ (docs/hardware.md).

A backend is opened at the loop's rate, then *serves* it: it calls ``tick(reading) -> (tau, stop)`` once per
period, with what the device measured, and applies the returned torque on theta [N m] for one period, until the
tick says stop; the tick that says stop returns zero torque, which the backend applies before it returns.
:meth:`Backend.close` always runs after (even on an error or Ctrl-C) and leaves the device with zero torque.

Who keeps time: the :class:`phantom_pin.hardware.ServoLoop`'s ``rate`` governs every backend. The plant and a
DAQ are paced by :class:`phantom_pin.hardware.timing.Pacer` on the wall clock (or not at all: the plant as fast
as possible, a DAQ whose reads block on its own sample clock); OpenHaptics by its own scheduler, set to that
rate (``hdSetSchedulerRate``), which calls the tick from its servo thread.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..device import Device

__all__ = ["Backend", "Reading", "Tick"]


@dataclass
class Reading:
    """One sample of the device: ``theta`` (3,) [rad] (the paper's angles, theta3 absolute); ``dtheta`` (3,)
    [rad/s] if the device measures it, else None (the loop estimates it from theta); ``gimbal`` (3,) [rad], the
    stylus gimbal's angles as the device reports them, or None; ``raw``: the device's own values of this sample
    by name (OpenHaptics: ``joint_angles`` (3,) [rad], ``transform`` (4, 4) with the translation in m), or None."""

    theta: np.ndarray
    dtheta: np.ndarray | None = None
    gimbal: np.ndarray | None = None
    raw: dict | None = None


#: ``tick(reading) -> (tau (3,) [N m on theta], stop)``: one period of the servo loop.
Tick = Callable[[Reading], tuple[np.ndarray, bool]]


class Backend:
    """Base of the servo loop's backends (module docstring). Subclasses set:

    - ``name`` (str); ``device``: the :class:`phantom_pin.device.Device` whose drives turn torques into the
      currents of the record (its actuation gives the clamps);
    - ``realtime``: whether ticks follow the wall clock (so the period jitter means something);
    - ``raw_fields``: {name: shape} of the ``Reading.raw`` values to record, after :meth:`open`;
    - ``has_gimbal``: whether readings carry gimbal angles, after :meth:`open`.
    """

    name = "backend"
    realtime = True

    def __init__(self, device: Device | None = None) -> None:
        if device is not None and not isinstance(device, Device):
            raise TypeError(f"device must be a phantom_pin.device.Device or None, got {type(device).__name__}")
        self.device = device if device is not None else Device()
        self.raw_fields: dict[str, tuple[int, ...]] = {}
        self.has_gimbal = False

    def open(self, rate: float) -> None:
        """Connect and prepare to run at ``rate`` [Hz]; raises :class:`phantom_pin.errors.DeviceError` if the device
        cannot."""
        raise NotImplementedError

    def serve(self, tick: Tick) -> None:
        """Call ``tick`` once per period until it returns stop, applying each torque (module docstring). A device
        failure raises :class:`phantom_pin.errors.DeviceError` after zero torque was commanded."""
        raise NotImplementedError

    def close(self) -> None:
        """Zero torque and release the device (idempotent; never raises for a device already closed)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"
