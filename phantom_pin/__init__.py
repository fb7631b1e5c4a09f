"""Dynamics toolkit of the PHANToM Premium 1.5, built on :mod:`phantom_description`.

The paper's equations as vectorised numpy code live in :mod:`phantom_pin.closed_form`; the identifiable
(base) parameter combinations in :mod:`phantom_pin.base_parameters`. Conventions: docs/conventions.md.
"""
