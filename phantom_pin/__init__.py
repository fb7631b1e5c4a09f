"""Dynamics toolkit of the PHANToM Premium 1.5, built on :mod:`phantom_description`.

- :func:`load` (from :mod:`phantom_pin.model`): the Pinocchio model in the paper's coordinates theta;
- :mod:`phantom_pin.closed_form`: the paper's equations as vectorised numpy code (errata applied);
- :mod:`phantom_pin.base_parameters`: the identifiable combinations of Table 2;
- :mod:`phantom_pin.friction`, :mod:`phantom_pin.simulation`: eq. (11)-(14) and time integration;
- :mod:`phantom_pin.viz`: meshcat scenes and self-contained HTML pages, no display or server needed.

Conventions: docs/conventions.md. ``load`` is imported lazily so that the closed form needs only numpy.
"""

from __future__ import annotations

from typing import Any

__all__ = ["load"]


def __getattr__(name: str) -> Any:
    if name == "load":
        from .model import load

        return load
    raise AttributeError(f"module 'phantom_pin' has no attribute {name!r}")
