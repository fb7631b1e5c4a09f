"""The command-line faces of the identification (called by phantom_pin.cli; no logic of their own)."""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

from phantom_description.base_parameters import BASE_NAMES

from ..errors import ModelMismatchWarning
from .estimation import DEFAULT_MAX_VIF, DEFAULT_MIN_SPEED, DEFAULT_PRECISE_RSD
from .files import mjcf_from_params, params_text, urdf_from_params

__all__ = ["identify_cli", "generate_from_params", "excitation_summary", "precision_summary", "add_identify_arguments"]


def add_identify_arguments(d: argparse.ArgumentParser) -> None:
    """The options of ``phantom-description identify`` (docs/identification.md)."""
    from .friction_models import FRICTION_MODELS
    from .payload import MOUNTINGS

    d.add_argument("data", type=Path, nargs="+",
                   help="one or more records fitted together: identification CSVs (time,theta1..3,tau1..3 or "
                        "current1..3), OpenHaptics logs (time,hd_joint_angle1..3,hd_joint_torque1..3 [mN m]) or DAQ "
                        "logs (time,counts1..3,current1..3)")
    d.add_argument("--out", type=Path, required=True, help="parameter file to write (params.toml)")
    d.add_argument("--method", choices=("wls", "ols", "consistent"), default="wls",
                   help="weighted (default), ordinary least squares, or physically consistent bodies")
    d.add_argument("--friction-model", choices=FRICTION_MODELS + ("auto",), default="coulomb-viscous",
                   help="friction to fit (default: %(default)s); auto: fit every model, validate each and keep the "
                        "recommended one")
    d.add_argument("--held-out", type=Path, nargs="+", default=None, metavar="DATA",
                   help="records to validate on, never fitted (else: k-fold cross-validation in time)")
    d.add_argument("--folds", type=int, default=4,
                   help="k of the cross-validation in time when no --held-out is given (default %(default)s; 0: none)")
    d.add_argument("--report", type=Path, default=None, help="write an HTML report (figures, diagnostics, validation)")
    d.add_argument("--cutoff", type=float, default=None, help="filter cut-off [Hz] (default: 10 x the data's bandwidth)")
    d.add_argument("--min-speed", type=float, default=None, help="drop equations below this speed [rad/s] (default 0.2)")
    d.add_argument("--torque-delay", type=float, default=0.0,
                   help="time [s] by which torques act after they are recorded (zero-order hold: half a step)")
    d.add_argument("--mounting", choices=MOUNTINGS, default="upright", help="how the arm was mounted (default: upright)")
    d.add_argument("--payload-mass", type=float, default=None, help="a known payload at the tool: its mass [kg]")
    d.add_argument("--payload-com", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="the payload's centre of mass [m] in the tool frame {t}")
    d.add_argument("--hd-signs", type=float, nargs=3, default=None, metavar=("S1", "S2", "S3"),
                   help="OpenHaptics logs: signs s_i of theta_i = s_i j_i + o_i (phantom_pin.device.HDConvention)")
    d.add_argument("--hd-offsets", type=float, nargs=3, default=None, metavar=("O1", "O2", "O3"),
                   help="OpenHaptics logs: offsets o_i [rad]")
    d.add_argument("--encoder-offset", type=float, nargs=3, default=None, metavar=("O1", "O2", "O3"),
                   help="DAQ logs: theta at zero counts [rad] (phantom_pin.device.Device)")
    d.add_argument("--encoder-direction", type=float, nargs=3, default=None, metavar=("D1", "D2", "D3"),
                   help="DAQ logs: +1 or -1 per encoder")
    d.add_argument("--motor-direction", type=float, nargs=3, default=None, metavar=("D1", "D2", "D3"),
                   help="DAQ logs: +1 or -1 per motor")


def _check_outputs(args) -> None:
    """The hardening rules: outputs distinct from each other and from every input, in existing folders."""
    inputs = [Path(p) for p in list(args.data) + list(args.held_out or [])]
    outs = [("--out", args.out)] + ([("--report", args.report)] if args.report is not None else [])
    for name, p in outs:
        for q in inputs:
            if Path(p).resolve() == q.resolve():
                raise ValueError(f"{name} {p} is the measurement file: the output would overwrite the data")
        if Path(p).is_dir():
            raise IsADirectoryError(21, f"{name}: is a directory, expected a file to write", str(p))
        if not Path(p).resolve().parent.is_dir():
            raise FileNotFoundError(2, f"{name}: folder does not exist", str(Path(p).parent))
    if args.report is not None and Path(args.report).resolve() == Path(args.out).resolve():
        raise ValueError(f"--out and --report must be different files, got {str(args.out)!r} for both")
    if (args.payload_mass is None) != (args.payload_com is None):
        raise ValueError("--payload-mass and --payload-com go together (the payload's mass [kg] and centre of mass [m])")
    if isinstance(args.folds, bool) or args.folds < 0 or args.folds == 1:
        raise ValueError(f"--folds must be 0 or at least 2, got {args.folds}")


def identify_cli(args: argparse.Namespace) -> int:
    """``phantom-description identify DATA... --out params.toml [--report FILE.html]``: fit, print the table, the
    diagnostics and the validation, write the files (all checked first, then written atomically)."""
    from ..device import Device, HDConvention
    from .comparison import compare_friction_models
    from .estimation import identify_records
    from .logs import load_record
    from .payload import Payload
    from .report import report_html

    t0 = time.perf_counter()
    _check_outputs(args)
    convention = None
    if args.hd_signs is not None or args.hd_offsets is not None:
        convention = HDConvention(signs=tuple(args.hd_signs or (1.0, 1.0, 1.0)),
                                  offsets=tuple(args.hd_offsets or (0.0, 0.0, 0.0)))
    device = None
    if args.encoder_offset is not None or args.encoder_direction is not None or args.motor_direction is not None:
        device = Device(offset=args.encoder_offset, encoder_direction=args.encoder_direction,
                        motor_direction=args.motor_direction)
    records, formats = [], []
    for p in args.data:
        rec, fmt = load_record(p, convention=convention, device=device)
        records.append(rec)
        formats.append(fmt)
    held = [load_record(p, convention=convention, device=device)[0] for p in args.held_out] if args.held_out else None
    payload = None if args.payload_mass is None else Payload(args.payload_mass, args.payload_com)
    min_speed = DEFAULT_MIN_SPEED if args.min_speed is None else args.min_speed
    options = dict(method=args.method, cutoff=args.cutoff, min_speed=min_speed, torque_delay=args.torque_delay,
                   mounting=args.mounting, payload=payload)
    folds = 0 if held is not None else args.folds
    comparison = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ModelMismatchWarning)
        if args.friction_model == "auto":
            comparison = compare_friction_models(records, held_out=held, folds=folds or 4, **options)
            result = comparison.results[comparison.recommended]
        else:
            result = identify_records(records, friction_model=args.friction_model, held_out=held, folds=folds,
                                      **options)
    source = ", ".join(f"{p} ({f})" for p, f in zip(args.data, formats))
    text = params_text(result, source=source, options={"min_speed": min_speed, "torque_delay": args.torque_delay},
                       comparison=comparison)
    page = None
    if args.report is not None:
        page = report_html(result, records, held_out=held, comparison=comparison, source=source)
    from phantom_description.files import atomic_write_text

    path = atomic_write_text(args.out, text)
    written = [str(path)]
    if page is not None:
        written.append(str(atomic_write_text(args.report, page)))
    n = sum(len(r[0]) for r in records)
    print(f"{n} samples in {len(records)} record(s) at {result.rate:.6g} Hz, bandwidth {result.bandwidth:.3g} Hz, "
          f"cut-off {result.cutoff:.3g} Hz, condition number {result.condition_number:.3g}, {result.n_equations} "
          f"equations ({100 * result.excluded_fraction:.0f} % dropped near zero speed), relative residual "
          f"{100 * result.relative_residual:.2f} %; friction model {result.friction_model}")
    print(result.table())
    for line in (excitation_summary(result), precision_summary(result)):
        if line:
            print(line)
    if result.diagnostics is not None:
        print(result.diagnostics.summary())
    v = result.validation or {}
    if "held_out" in v:
        print(f"held-out error {100 * v['held_out']['relative_rms']:.3f} % ({v['held_out']['records']} record(s))")
    if "kfold" in v:
        print(f"{v['kfold']['folds']}-fold cross-validation in time: error {100 * v['kfold']['relative_rms']:.3f} %")
    if comparison is not None:
        print(comparison.table())
    for w in caught:
        if not issubclass(w.category, ModelMismatchWarning):
            print(f"warning: {w.message}", file=sys.stderr)
    print(f"wrote {', '.join(written)} in {time.perf_counter() - t0:.1f} s")
    return 0


def excitation_summary(result) -> str:
    """One line on the excitation: the condition number, and the base parameters whose columns are nearly
    combinations of the others (variance inflation factor above the threshold), for the command line."""
    poor = [n for n, ok in zip(BASE_NAMES, result.well_excited) if not ok]
    head = f"excitation: condition number {result.condition_number:.3g}, largest variance inflation factor " \
           f"{max(result.vif):.3g} ({BASE_NAMES[int(result.vif.argmax())]})"
    if not poor:
        return head + f": every base parameter well excited (VIF <= {DEFAULT_MAX_VIF:g})"
    return (head + f"; not well excited: {', '.join(poor)} (VIF above {DEFAULT_MAX_VIF:g}: their columns are nearly "
            "combinations of the others; record a richer motion: phantom_pin.identification.design_excitation)")


def precision_summary(result) -> str | None:
    """One line naming the base parameters determined to worse than the precision threshold, or None."""
    if result.precise is None:
        return None
    loose = [n for n, ok, w in zip(BASE_NAMES, result.precise, result.well_excited) if not ok and w]
    if not loose:
        return None
    return (f"{len(BASE_NAMES) - len(loose)} of {len(BASE_NAMES)} base parameters precise; wider than "
            f"{100 * DEFAULT_PRECISE_RSD:g} % relative standard deviation: {', '.join(loose)} (well excited: a longer "
            "record narrows them as 1 / sqrt(duration); trust them within their standard deviations)")


def generate_from_params(args: argparse.Namespace) -> int:
    """``phantom-description generate --params params.toml --output FILE [--mjcf FILE] [--gimbal [--gimbal-mass
    KG]]``: the identified device's URDF (and its MJCF; with its stylus gimbal)."""
    if args.output is None:
        print("phantom-description generate: error: --params needs --output (the URDF file to write)", file=sys.stderr)
        return 2
    if args.check:
        print("phantom-description generate: error: --check and --params cannot be combined", file=sys.stderr)
        return 2
    if getattr(args, "mjcf", None) is not None and Path(args.mjcf).resolve() == Path(args.output).resolve():
        print("phantom-description generate: error: --mjcf and --output name the same file", file=sys.stderr)
        return 2
    gimbal, mass = getattr(args, "gimbal", False), getattr(args, "gimbal_mass", None)
    paths = [urdf_from_params(args.params, args.output, prefix=getattr(args, "prefix", ""), gimbal=gimbal,
                              gimbal_mass=mass)]
    if getattr(args, "mjcf", None) is not None:
        paths.append(mjcf_from_params(args.params, args.mjcf, gimbal=gimbal, gimbal_mass=mass))
    print(f"wrote {', '.join(map(str, paths))} from {args.params}")
    return 0
