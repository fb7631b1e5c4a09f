"""Files of the identification: the measurement CSV in, the parameter file ``params.toml`` out, a URDF from it.

Measurement CSV (docs/identification.md):

    time,theta1,theta2,theta3,tau1,tau2,tau3
    0.000,0.0012,-0.0003,0.0871,0.0113,-0.0152,-0.0064
    ...

- a header naming the columns (any order, further columns ignored; a byte-order mark is accepted); text, at most
  MAX_CSV_BYTES (256 MB, about 40 minutes at 1 kHz);
- ``time`` [s] strictly increasing and uniformly sampled; ``theta1..theta3`` the paper's motor angles [rad]
  (theta3 absolute, docs/conventions.md) as the encoders give them; ``tau1..tau3`` the joint torques on
  theta [N m], i.e. motor torque x transmission ratio;
- instead of the torques, the motor currents ``current1..current3`` [A]: tau_i = ratio_i x kt x current_i
  with the transmission ratios and the torque constant of the data file.

``params.toml`` holds the 14 base parameters with their standard deviations, pi (18,) in the paper's order,
how they were obtained, the set-up ([setup]: mounting, payload), the friction model's extra parameters
([friction]: breakaway, Stribeck velocity and shape, ripple), the diagnostics ([diagnostics]), the validation
errors ([validation]: held-out, k-fold, the model comparison) and (consistent fit) the segment bodies. :func:`urdf_from_params` writes the URDF of
the identified device: the bodies from the file, or else bodies realising its base parameters
(:func:`bodies_from_params`), through the one generator (:func:`identified_data`: a device data set).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from phantom_description.device_data import DeviceData, load_device_data
from phantom_description.files import atomic_write_text
from phantom_description.inertia import Body

from ..base_parameters import BASE_NAMES
from ..csv_table import read_csv_table
from ..errors import IdentificationDataError
from .result import IdentificationResult

__all__ = ["CSV_COLUMNS", "CURRENT_COLUMNS", "load_identification_csv", "write_params", "params_text", "load_params",
           "bodies_from_params", "identified_data", "urdf_from_params", "mjcf_from_params", "PARAMS_SCHEMA",
           "MAX_CSV_BYTES"]

CSV_COLUMNS = ("time", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3")
CURRENT_COLUMNS = ("current1", "current2", "current3")
PARAMS_SCHEMA = "phantom-premium identification 1"
#: Largest measurement CSV read [bytes] (checked before parsing; /dev/zero and the like are refused).
MAX_CSV_BYTES = 256 * 1024 * 1024
#: Bound on a params.toml [bytes] (one is about 4 kB).
MAX_PARAMS_BYTES = 1 << 20
_UNITS = ["kg m^2"] * 6 + ["N m"] * 5 + ["N m s/rad"] * 3


def load_identification_csv(path: str | os.PathLike, data: DeviceData | None = None
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times (n,) [s], theta (n, 3) [rad], tau (n, 3) [N m]) from a measurement CSV (module docstring).

    Raises OSError for an unreadable file and :class:`IdentificationDataError` naming the file, the line and
    the problem (missing columns, a field that is not a number, NaN, too few rows, times not increasing). Read
    by the one CSV reader, :func:`phantom_pin.csv_table.read_csv_table`.
    """
    table = read_csv_table(path, CSV_COLUMNS[:4], alternatives=(CSV_COLUMNS[4:], CURRENT_COLUMNS),
                           what="identification CSV", max_bytes=MAX_CSV_BYTES, error=IdentificationDataError,
                           limit_name="phantom_pin.identification.files.MAX_CSV_BYTES, about 40 minutes at 1 kHz; "
                                      "split the record or decimate it", min_rows=3)
    path, a = table.path, table.values
    currents = table.columns[4:] == CURRENT_COLUMNS
    dt = np.diff(a[:, 0])
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0]) + 1
        raise IdentificationDataError(f"{path}, line {table.lines[i]}: time is not strictly increasing (data row "
                                      f"{i + 1}): {a[i, 0]!r} s after {a[i - 1, 0]!r} s")
    tau = a[:, 4:7]
    if currents:
        from phantom_description.actuation import load_actuation

        tau = load_actuation(data).torque_from_currents(tau)
    return a[:, 0], a[:, 1:4], tau


def _f(x: float) -> str:
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"non-finite number in params: {x}")
    return repr(x)


def _vec(v) -> str:
    return "[" + ", ".join(_f(x) for x in np.ravel(v)) + "]"


def _mat(v) -> str:
    return "[" + ", ".join(_vec(row) for row in np.atleast_2d(v)) + "]"


def _toml_str(x: str) -> str:
    return json.dumps(str(x))


def _validation_lines(validation: dict | None, comparison=None) -> list[str]:
    lines: list[str] = []
    if not validation and comparison is None:
        return lines
    lines += ["", "# validation: relative RMS of predicted minus measured filtered torque (docs/identification.md)",
              "[validation]"]
    h = (validation or {}).get("held_out")
    if h:
        lines += [f"held_out_records = {int(h['records'])}",
                  f"held_out_relative_rms = {_f(h['relative_rms'])}  # equations faster than min_speed",
                  f"held_out_relative_rms_joint = {_vec(h['relative_rms_joint'])}",
                  f"held_out_relative_rms_all = {_f(h['relative_rms_all'])}  # every sample, reversals included",
                  f"held_out_rms = {_vec(h['rms'])}  # N m per joint"]
    k = (validation or {}).get("kfold")
    if k:
        lines += [f"folds = {int(k['folds'])}",
                  f"kfold_relative_rms = {_f(k['relative_rms'])}  # k-fold in time, pooled",
                  f"kfold_relative_rms_joint = {_vec(k['relative_rms_joint'])}",
                  f"kfold_per_fold = {_vec(k['per_fold'])}"]
    if comparison is not None:
        lines += ["", "[validation.comparison]", f"recommended = {_toml_str(comparison.recommended)}",
                  f"basis = {_toml_str(comparison.basis)}"]
        lines += [f"{_toml_str(m)} = {_f(e)}" for m, e in comparison.errors.items()]
    return lines


def write_params(path: str | os.PathLike, result: IdentificationResult, source: str = "",
                 options: dict | None = None, comparison=None) -> Path:
    """Write ``result`` as ``params.toml`` (atomically; the text of :func:`params_text`)."""
    return atomic_write_text(path, params_text(result, source, options, comparison))


def params_text(result: IdentificationResult, source: str = "", options: dict | None = None,
                comparison=None) -> str:
    """The ``params.toml`` text of ``result``: the base parameters, pi, the set-up, the friction model's extra
    parameters ([friction]), the diagnostics, the validation ([validation], with ``comparison``, a
    validation.ModelComparison, its errors and recommendation) and (consistent fit) the bodies."""
    lines = [
        "# Identified parameters of a PHANToM Premium 1.5, written by phantom_pin.identification",
        "# (`phantom-description identify`). Base parameters: docs/parameters.md; method: docs/identification.md.",
        "# Build its URDF: phantom-description generate --params THIS_FILE --output my_premium.urdf",
        f'schema = "{PARAMS_SCHEMA}"',
        "",
        "[identification]",
        f'method = "{result.method}"',
        f'friction_model = "{result.friction_model}"',
        f"source = {json.dumps(source)}",
        f"records = {int(result.n_records)}",
        f"sampling_rate = {result.rate:.12g}  # Hz",
        f"bandwidth = {result.bandwidth:.12g}  # Hz",
        f"cutoff = {result.cutoff:.12g}  # Hz, Butterworth order 4, zero phase",
        f"condition_number = {_f(result.condition_number)}  # column-scaled base regressor",
        f"equations = {int(result.n_equations)}",
        f"excluded_fraction = {_f(result.excluded_fraction)}  # near-zero speed",
        f"relative_residual = {_f(result.relative_residual)}",
        f"residual_rms = [{', '.join(_f(v) for v in result.residual_rms)}]  # N m per joint",
        f"hac_lags = {int(result.hac_lags)}  # Newey-West lags of the standard deviations",
        f'pi_note = "{result.pi_note}"',
    ]
    for k, v in (options or {}).items():
        lines.append(f"{k} = {_f(v)}")
    lines += ["", "# the set-up of the measurement; the parameters are the bare arm's, upright", "[setup]",
              f'mounting = "{result.mounting}"']
    if result.payload is not None:
        pl = result.payload
        lines += ["", "[setup.payload]", f"name = {_toml_str(pl.name)}", f"mass = {_f(pl.mass)}  # kg",
                  f"com = {_vec(pl.com)}  # m, in the tool frame", f"inertia = {_mat(pl.inertia)}  # kg m^2 about the COM"]
    std_iid = result.std_iid if result.std_iid is not None else np.full(14, np.nan)
    precise = result.precise if result.precise is not None else np.zeros(14, bool)
    vif = result.vif if result.vif is not None else np.full(14, np.nan)
    lines += ["", "# value, standard deviation (SI; Newey-West, and with white residuals), whether the data determine",
              "# it precisely (relative sd < 0.2 %) and excite it well (variance inflation factor <= 10)", "[base]"]
    for k, name in enumerate(BASE_NAMES):
        lines.append(f'{name} = {{ value = {_f(result.base[k])}, std = {_f(result.std[k])}, std_iid = '
                     f'{_f(std_iid[k]) if np.isfinite(std_iid[k]) else "nan"}, unit = "{_UNITS[k]}", precise = '
                     f"{'true' if precise[k] else 'false'}, well_excited = {'true' if result.well_excited[k] else 'false'}"
                     f", vif = {_f(vif[k]) if np.isfinite(vif[k]) else 'nan'} }}")
    if result.friction_model != "coulomb-viscous":
        lines += ["", "# friction beyond eq. (11): phantom_pin.identification.friction_models; pi13..pi15 are the",
                  "# sliding (Coulomb) levels", "[friction]", f'model = "{result.friction_model}"']
        units = {"breakaway": "N m", "stribeck_velocity": "rad/s", "stribeck_shape": "1", "ripple_cos": "N m",
                 "ripple_sin": "N m"}
        for name in ("breakaway", "stribeck_velocity", "stribeck_shape"):
            lines.append(f'{name} = {{ values = {_vec(getattr(result, name))}, std = '
                         f'{_vec(result.friction_std[name])}, unit = "{units[name]}" }}')
        if result.ripple_cos is not None:
            for name in ("ripple_cos", "ripple_sin"):
                lines.append(f'{name} = {{ values = {_mat(getattr(result, name))}, std = '
                             f'{_mat(result.friction_std[name])}, unit = "{units[name]}" }}')
            lines.append(f"ratio = {_vec(result.ratio)}  # motor angle = ratio x theta")
    d = result.diagnostics
    if d is not None:
        lines += ["", "# residuals against the noise floor, whiteness, structure (docs/identification.md)",
                  "[diagnostics]", f"noise_floor = {_vec(d.noise_floor)}  # N m per joint",
                  f"floor_ratio = {_vec(d.floor_ratio)}", f"correlation_ratio = {_vec(d.correlation_ratio)}",
                  "mismatches = [" + ", ".join(_toml_str(f"{j}: {c}") for j, c, _ in d.mismatches) + "]"]
    lines += _validation_lines(result.validation, comparison)
    lines += ["", "# pi1..pi18 of eq. (17) in SI, reproducing the fit", "[pi]",
              f"values = [{', '.join(_f(v) for v in result.pi)}]"]
    if result.bodies:
        lines += ["", "# physically consistent segment bodies (phantom_description.inertia.Body): mass [kg], COM",
                  "# offset s [m], second moments about the COM [kg m^2] (x lateral, y up, z forward at theta = 0)"]
        for name, b in result.bodies.items():
            lines += [f"[bodies.{name}]", f"mass = {_f(b.mass)}", f"s = {_f(b.s)}",
                      f"second_moments = [{', '.join(_f(v) for v in b.second_moments)}]"]
    return "\n".join(lines) + "\n"


def load_params(path: str | os.PathLike) -> dict:
    """Read and check a ``params.toml``: returns {"base": (14,), "std": (14,), "pi": (18,), "bodies": dict | None,
    "identification": dict, "friction": dict | None (the [friction] values as arrays), "setup": dict,
    "validation": dict, "diagnostics": dict}. Raises OSError (unreadable) or ValueError naming the key."""
    from phantom_description.files import parse_toml, read_input_bytes

    path = Path(path)
    try:
        text = read_input_bytes(path, "params file", MAX_PARAMS_BYTES,
                                "phantom_pin.identification.files.MAX_PARAMS_BYTES").decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a UTF-8 TOML file") from None
    raw = parse_toml(text, f"params file {path}")
    if raw.get("schema") != PARAMS_SCHEMA:
        raise ValueError(f"{path}: 'schema' must be {PARAMS_SCHEMA!r} (a file of `phantom-description identify`), "
                         f"got {raw.get('schema')!r}")
    try:
        base = np.array([float(raw["base"][n]["value"]) for n in BASE_NAMES])
        std = np.array([float(raw["base"][n]["std"]) for n in BASE_NAMES])
        pi = np.array([float(v) for v in raw["pi"]["values"]])
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"{path}: missing or malformed [base] / [pi] entry: {e!r}") from None
    if pi.shape != (18,) or not (np.all(np.isfinite(pi)) and np.all(np.isfinite(base))):
        raise ValueError(f"{path}: [pi] values must be 18 finite numbers and [base] values finite")
    friction = None
    if "friction" in raw:
        from .friction_models import check_friction_model

        f = raw["friction"]
        try:
            friction = {"model": check_friction_model(f.get("model"))}
            for name, v in f.items():
                if isinstance(v, dict):
                    friction[name] = np.array(v["values"], dtype=float)
                    friction[name + "_std"] = np.array(v["std"], dtype=float)
                elif name == "ratio":
                    friction[name] = np.array(v, dtype=float)
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"{path}: malformed [friction] entry: {e!r}") from None
        for name in ("breakaway", "stribeck_velocity", "stribeck_shape"):
            if name not in friction or friction[name].shape != (3,) or not np.all(np.isfinite(friction[name])):
                raise ValueError(f"{path}: [friction].{name} must hold 3 finite values")
    bodies = None
    if "bodies" in raw:
        bodies = {}
        for name in ("a", "b", "cd", "ef", "g"):
            try:
                t = raw["bodies"][name]
                sm = tuple(float(v) for v in t["second_moments"])
                bodies[name] = Body(name, float(t["mass"]), float(t["s"]), sm)
            except (KeyError, TypeError, ValueError) as e:
                raise ValueError(f"{path}: missing or malformed [bodies.{name}] (mass, s, second_moments): {e!r}") from None
            if len(sm) != 3:
                raise ValueError(f"{path}: [bodies.{name}].second_moments must have 3 values")
    return {"base": base, "std": std, "pi": pi, "bodies": bodies, "identification": raw.get("identification", {}),
            "friction": friction, "setup": raw.get("setup", {}), "validation": raw.get("validation", {}),
            "diagnostics": raw.get("diagnostics", {})}


def bodies_from_params(params: dict, data: DeviceData | None = None, length_set: str = "default") -> dict[str, Body]:
    """Physical bodies of an identified device: the file's (checked), or bodies realising its base parameters.

    Without bodies in the file (an ordinary or weighted least-squares result): the one inertia solve of
    phantom_description.inertia_solve (``bodies_for_pi``: the 13 free values closest to the prior bodies that
    realise the identified base combinations exactly, as for Table 2, docs/inertias.md). An estimate that no
    physical bodies realise raises InertiaError naming the condition that fails; identify with
    ``method="consistent"`` then (its bodies are stored in the file and used as they are).
    """
    from phantom_description.inertia_solve import bodies_for_pi

    data = data or load_device_data()
    if params.get("bodies"):
        for b in params["bodies"].values():
            b.check_physical()
        return dict(params["bodies"])
    return bodies_for_pi(params["pi"], data, length_set)


def identified_data(bodies: dict[str, Body], friction, data: DeviceData | None = None,
                    length_set: str = "default", source: str = "") -> DeviceData:
    """The device data set of an identified device: ``data`` (default: the packaged file) with its Table 2
    replaced by eq. (10) of ``bodies`` and the identified ``friction`` (6,) (pi13..pi18), and its
    [inertia_solution] by the bodies' free values, so that the one URDF generator
    (phantom_description.urdf_writer, via inertia.table2_bodies) builds exactly these bodies."""
    import copy

    from phantom_description.inertia import FREE_NAMES, pi_segments

    data = data or load_device_data()
    raw = copy.deepcopy(data.raw)
    pi12 = pi_segments(bodies, data.lengths(length_set), data.g)
    scale = float(raw["table2"]["printed_scale"])
    raw["sources"]["identification"] = f"identified with phantom_pin.identification {source}".strip()
    raw["table2"]["source"] = "identification"
    raw["table2"]["printed"] = [float(v / scale) for v in np.concatenate([pi12, np.asarray(friction, float)])]
    a, b, cd, ef = (bodies[k] for k in ("a", "b", "cd", "ef"))
    free = (a.mass, a.s, b.mass, cd.mass, ef.mass, *a.second_moments, *b.second_moments, cd.second_moments[0],
            ef.second_moments[0])
    for k, v in zip(FREE_NAMES, free):
        raw["inertia_solution"][k] = {"value": float(v), "unit": raw["inertia_solution"][k]["unit"],
                                      "source": "identification"}
    return DeviceData(raw, None)


def _identified_from_params(params_path, data: DeviceData | None) -> tuple[DeviceData, str]:
    import hashlib

    data = data or load_device_data()
    params = load_params(params_path)
    bodies = bodies_from_params(params, data)
    digest = hashlib.sha256(Path(params_path).read_bytes()).hexdigest()[:16]
    ident = identified_data(bodies, params["pi"][12:], data, source=Path(params_path).name)
    note = (f"identified bodies ({Path(params_path).name}, sha256 {digest}..., method "
            f"{params['identification'].get('method', '?')}; phantom_pin.identification), physically consistent")
    return ident, note


def urdf_from_params(params_path: str | os.PathLike, output: str | os.PathLike,
                     data: DeviceData | None = None, prefix: str = "", gimbal: bool = False,
                     gimbal_mass: float | None = None) -> Path:
    """Write the URDF of the device identified in ``params_path`` to ``output`` (atomically); ``prefix``,
    ``gimbal`` and ``gimbal_mass`` as phantom_description.urdf_writer.generate_urdf's (before every name; the
    stylus gimbal variant, its mass)."""
    from phantom_description.urdf_writer import generate_urdf

    ident, note = _identified_from_params(params_path, data)
    return atomic_write_text(output, generate_urdf(ident, prefix=prefix, inertials_note=note, gimbal=gimbal,
                                                   gimbal_mass=gimbal_mass))


def mjcf_from_params(params_path: str | os.PathLike, output: str | os.PathLike,
                     data: DeviceData | None = None, gimbal: bool = False, gimbal_mass: float | None = None) -> Path:
    """Write the native MJCF (phantom_description.mjcf_writer) of the device identified in ``params_path``:
    its bodies and its Coulomb friction (as frictionloss; the MJCF writer does not carry viscous terms);
    ``gimbal``, ``gimbal_mass``: the stylus gimbal variant, as :func:`urdf_from_params`."""
    from phantom_description.mjcf_writer import generate_mjcf

    ident, note = _identified_from_params(params_path, data)
    text = generate_mjcf(ident, gimbal=gimbal, gimbal_mass=gimbal_mass)
    head, sep, rest = text.partition("?>\n") if text.startswith("<?xml") else ("", "", text)
    comment = f"<!-- {note.replace('--', '-')} -->\n"
    return atomic_write_text(output, head + sep + comment + rest)
