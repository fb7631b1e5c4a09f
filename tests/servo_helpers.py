"""What the servo-loop tests (tests/test_hardware.py, tests/test_openhaptics.py) give their plants and loops: a
hand that holds the tool, and a gravity law that presses Ctrl-C once."""

from __future__ import annotations

import signal

import numpy as np


def holding_hand(model, theta0, release=0.5, then=None):
    """A hand holding the tool at its start point (a 300 N/m, 3 N s/m spring on the tool point at theta0) until
    ``release`` [s], then ``then(t, theta, dtheta)`` or nothing: a tool force (3,) [N] in {s}."""
    p0 = model.tool_point(theta0)

    def hand(t, th, dth):
        if t < release:
            p, Jp = model.fast.tool_point_jacobian(th)
            return -300.0 * (p - p0) - 3.0 * (Jp @ dth)
        return np.zeros(3) if then is None else then(t, th, dth)

    return hand


def gravity_law_interrupted_at(model, at: float, sent: list):
    """Gravity compensation that raises SIGINT once, at the first call at t >= ``at`` [s] (appending t to ``sent``),
    as a user's Ctrl-C during a run."""

    def law(t, theta, dtheta):
        if t >= at and not sent:
            sent.append(t)
            signal.raise_signal(signal.SIGINT)
        return model.fast.gravity(theta)

    return law
