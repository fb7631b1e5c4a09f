"""Identify your own Premium 1.5: excitation, estimation of the base parameters and of the friction, diagnostics,
validation, a URDF from the result.

- :mod:`.excitation`: periodic finite-Fourier-series trajectories inside every limit, optimised for the
  condition number of the column-scaled base regressor (:func:`design_excitation`);
- :mod:`.filtering`: the data's bandwidth, the cut-off, zero-phase filtering and differentiation;
- :mod:`.friction_models`: Coulomb-viscous (eq. 11), Stribeck, Stribeck plus ripple in the motor angle;
- :mod:`.payload`: the set-up, mounting upright or upside down, a known payload at the tool;
- :mod:`.estimation`: :func:`identify` and :func:`identify_records` (least squares with parallel filtering,
  Coulomb-sign handling, a nonlinear refinement of the Stribeck curve, Newey-West standard deviations),
  :func:`prediction_error` on held-out data, :func:`filtered_data` (the equations as the fit sees them),
  :func:`residuals` (the identified model against a record);
- :mod:`.diagnostics`: the residuals against the noise floor, velocity, position and whiteness;
  :class:`ModelMismatchWarning` when they show structure the model cannot explain;
- :mod:`.equations` (the filtered equations and the fit behind them), :mod:`.result` (the result and what it
  predicts);
- :mod:`.validation`: held-out records, k-fold cross-validation in time; :mod:`.comparison`:
  :func:`compare_friction_models` (which friction model to use);
- :mod:`.consistent`: the physically consistent fit over the segment bodies;
- :mod:`.synthetic`: data with a known truth (a perturbed device simulated with Pinocchio);
- :mod:`.files`: the identification CSV and the parameter file ``params.toml``; :mod:`.logs`: OpenHaptics and
  DAQ logs; :mod:`.report`: the HTML report of a fit.

Only the 14 base parameters (phantom_pin.base_parameters, docs/parameters.md) are identifiable.
Method and measured accuracy: docs/identification.md.
"""

from __future__ import annotations

from ..errors import IdentificationDataError, IdentificationError, ModelMismatchWarning
from .comparison import ModelComparison, compare_friction_models
from .diagnostics import MISMATCH_CAUSES, Diagnostics
from .estimation import (
    METHODS,
    FilteredData,
    IdentificationResult,
    Residuals,
    filtered_data,
    identify,
    identify_records,
    pi_from_base,
    prediction_error,
    residuals,
)
from .excitation import ExcitationDesign, FourierExcitation, condition_number, design_excitation
from .friction_models import FRICTION_MODELS
from .payload import MOUNTINGS, Payload

__all__ = [
    "METHODS", "FRICTION_MODELS", "MOUNTINGS", "MISMATCH_CAUSES", "FilteredData", "IdentificationDataError",
    "IdentificationError", "IdentificationResult", "ModelMismatchWarning", "Diagnostics", "Payload",
    "ModelComparison", "compare_friction_models", "filtered_data", "identify", "identify_records", "pi_from_base",
    "prediction_error", "Residuals", "residuals", "ExcitationDesign", "FourierExcitation", "condition_number", "design_excitation",
]
