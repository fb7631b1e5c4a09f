"""Validation of an identification: held-out records, k-fold cross-validation in time, and a model comparison.

- **Held-out records** (``identify_records(..., held_out=[...])``): records never fitted, filtered as the fit's
  (its cut-off, mounting, payload, torque delay) and predicted by the identified model; the error is the RMS of
  predicted minus measured filtered torque over the equations faster than the fit's ``min_speed``, relative to
  the RMS of the measured torque (``relative_rms``; per joint ``relative_rms_joint``), and over all samples
  (``relative_rms_all``: through the velocity reversals, where no sgn model follows a real friction).
- **k-fold in time** (``folds=k``): the fitted records' decimated rows, in time order, are cut into k contiguous
  blocks; each block is predicted by the model fitted on the rest, less a guard of one filter reach (3 / cut-off)
  on each side of the block, so that the zero-phase filter carries no noise of the block into the fit ("hv-block"
  cross-validation, Racine 2000). The nonlinear Stribeck parameters are refitted in every fold. The error of each
  fold as above; ``relative_rms`` pools them.

The model comparison that builds on it: phantom_pin.identification.comparison.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ..errors import IdentificationError, ModelMismatchWarning
from .equations import _enough_equations, _fit, _prepare_records
from .result import _assemble, _model_columns

__all__ = ["validate", "DEFAULT_FOLDS"]

#: Folds of the cross-validation in time of the command line and of compare_friction_models.
DEFAULT_FOLDS = 4


def _pooled(errors: list[tuple[np.ndarray, np.ndarray]]) -> dict:
    """Relative RMS over the pooled (error (m, 3), measured (m, 3)) pairs (zeros where not used)."""
    e = np.vstack([a for a, _ in errors])
    t = np.vstack([b for _, b in errors])
    used = np.sum(t != 0.0, axis=0)
    return {"relative_rms": float(np.linalg.norm(e) / np.linalg.norm(t)),
            "relative_rms_joint": np.linalg.norm(e, axis=0) / np.linalg.norm(t, axis=0),
            "rms": np.sqrt(np.sum(e**2, axis=0) / np.maximum(used, 1))}


def _record_errors(result, rec, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    X, x = _model_columns(result, rec)
    return (X @ x - rec.tf) * keep, rec.tf * keep


def _held_out(result, held_out, settings) -> dict:
    recs = _prepare_records(held_out, result.cutoff, settings["min_speed"], settings["torque_delay"],
                            settings["mounting"], settings["payload"], settings["data"], settings["length_set"],
                            what="held-out record")
    fast = [_record_errors(result, rec, rec.keep) for rec in recs]
    every = [_record_errors(result, rec, np.ones_like(rec.keep)) for rec in recs]
    out = _pooled(fast)
    out["relative_rms_all"] = _pooled(every)["relative_rms"]
    out["records"] = len(recs)
    out["per_record"] = [float(np.linalg.norm(e) / np.linalg.norm(t)) for e, t in fast]
    return out


def _kfold(result, recs, folds: int, ratio, harmonics: int) -> dict:
    times = np.concatenate([rec.times for rec in recs])
    order = np.argsort(times, kind="stable")
    owner = np.concatenate([np.full(rec.idx.size, k) for k, rec in enumerate(recs)])[order]
    row = np.concatenate([np.arange(rec.idx.size) for rec in recs])[order]
    blocks = np.array_split(np.arange(order.size), folds)
    errs, per_fold = [], []
    for blk in blocks:
        test = [np.zeros(rec.idx.size, bool) for rec in recs]
        guard = [np.zeros(rec.idx.size, bool) for rec in recs]
        for k in blk:
            test[owner[k]][row[k]] = True
        for k, rec in enumerate(recs):
            reach = int(np.ceil(3.0 * rec.rate / rec.cutoff / rec.step))  # one filter reach, in decimated rows
            if test[k].any():
                from scipy.ndimage import binary_dilation

                guard[k] = binary_dilation(test[k], iterations=reach) & ~test[k]
        train = [dataclasses.replace(rec, keep=rec.keep & ~(test[k] | guard[k])[:, None]) for k, rec in enumerate(recs)]
        if not _enough_equations(train):
            raise IdentificationError(f"folds = {folds}: a fold leaves too few equations to fit; use fewer folds or "
                                      "longer records")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ModelMismatchWarning)
            fit = _fit(train, result.friction_model, "wls" if result.method == "consistent" else result.method,
                       ratio, harmonics, result.hac_lags)
            sub = _assemble(train, fit, result.friction_model, "wls" if result.method == "consistent" else result.method,
                            ratio, harmonics, None, None, "default", 0.0, np.inf, np.inf,
                            {"mounting": result.mounting, "payload": result.payload, "min_speed": result.min_speed,
                             "torque_delay": result.torque_delay})
        fe = [_record_errors(sub, rec, rec.keep & test[k][:, None]) for k, rec in enumerate(recs) if test[k].any()]
        errs += fe
        per_fold.append(_pooled(fe)["relative_rms"])
    out = _pooled(errs)
    out["folds"] = folds
    out["per_fold"] = per_fold
    return out


def validate(result, recs, fit, *, held_out=None, folds: int = 0, ratio=None, harmonics: int = 3,
             settings: dict | None = None) -> dict:
    """The validation of ``result`` (module docstring): {"held_out": {...}} and/or {"kfold": {...}}."""
    out = {}
    if held_out is not None:
        out["held_out"] = _held_out(result, held_out, settings or {})
    if folds:
        out["kfold"] = _kfold(result, recs, int(folds), ratio, harmonics)
    return out
