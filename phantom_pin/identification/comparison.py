"""The friction models compared on held-out data, and the one to use recommended.

:func:`compare_friction_models`: every friction model fitted (phantom_pin.identification.estimation.
identify_records) and validated the same way (phantom_pin.identification.validation: on held-out records if
given, else by k-fold cross-validation in time); the **recommended** one is the simplest whose validation error
is within ``RECOMMEND_TOLERANCE`` (1 %, relative) of the smallest: a richer model must predict new data better by
more than that to be worth its parameters. ``phantom-description identify --friction-model auto`` keeps it.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

from ..errors import ModelMismatchWarning
from .friction_models import FRICTION_MODELS, n_extra
from .validation import DEFAULT_FOLDS

__all__ = ["ModelComparison", "compare_friction_models", "RECOMMEND_TOLERANCE"]

#: Relative margin of the validation error within which the simpler friction model is recommended.
RECOMMEND_TOLERANCE = 0.01


@dataclass(frozen=True)
class ModelComparison:
    """Every friction model fitted and validated alike: ``results`` {model: IdentificationResult}, ``errors``
    {model: validation relative RMS (held-out if given, else k-fold)}, ``basis`` ("held-out" or "k-fold"),
    ``parameters`` {model: number of parameters}, ``warnings`` {model: causes of the ModelMismatchWarnings
    raised}, ``recommended`` (module docstring)."""

    results: dict
    errors: dict
    basis: str
    parameters: dict
    warnings: dict
    recommended: str

    def table(self) -> str:
        """Plain text: one line per model, the recommended one marked."""
        lines = [f"{'friction model':16s} {'parameters':>10s} {self.basis + ' error %':>16s}  mismatch warnings"]
        for m in self.results:
            mark = "  <- recommended" if m == self.recommended else ""
            lines.append(f"{m:16s} {self.parameters[m]:10d} {100 * self.errors[m]:16.3f}  "
                         f"{', '.join(self.warnings[m]) or 'none'}{mark}")
        return "\n".join(lines)


def compare_friction_models(records, *, held_out=None, folds: int = DEFAULT_FOLDS, models=FRICTION_MODELS,
                            **options) -> ModelComparison:
    """Fit ``records`` with each friction model of ``models`` and validate each on ``held_out`` records (if given)
    or by ``folds``-fold cross-validation in time; recommend one (module docstring). ``options`` go to
    phantom_pin.identification.estimation.identify_records (method, torque_delay, mounting, ...).
    Each fit's ModelMismatchWarnings are caught and listed, not re-raised."""
    from .estimation import identify_records
    from .friction_models import RIPPLE_HARMONICS, check_friction_model

    models = tuple(check_friction_model(m) for m in models)
    if not models:
        raise ValueError("models must name at least one friction model")
    results, errors, params, warned = {}, {}, {}, {}
    basis = "held-out" if held_out is not None else "k-fold"
    for m in models:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ModelMismatchWarning)
            r = identify_records(records, friction_model=m, held_out=held_out, folds=0 if held_out is not None else folds,
                                 **options)
        results[m] = r
        errors[m] = r.validation["held_out" if held_out is not None else "kfold"]["relative_rms"]
        h = options.get("harmonics", RIPPLE_HARMONICS)
        params[m] = 14 + n_extra(m, h) + (6 if m != "coulomb-viscous" else 0)
        warned[m] = [f"{w.message.joint}: {w.message.cause}" for w in caught
                     if issubclass(w.category, ModelMismatchWarning)]
    best = min(errors.values())
    order = [m for m in FRICTION_MODELS if m in models]
    recommended = next(m for m in order if errors[m] <= best * (1.0 + RECOMMEND_TOLERANCE))
    return ModelComparison(results, errors, basis, params, warned, recommended)
