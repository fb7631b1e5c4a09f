"""The ``phantom-description`` command: a thin face over phantom_description and phantom_pin.

::

    phantom-description generate [--check] [--output FILE] [--prefix left_]   write (or check) the URDF and MJCF
    phantom-description generate --gimbal [--gimbal-mass KG --output FILE [--mjcf FILE]]  the stylus gimbal variant
    phantom-description show --html FILE [--theta T1 T2 T3 | --trajectory workspace|FILE.csv]
    phantom-description report [--html FILE] [--samples N]  the main job: generate, validate, export a page
    phantom-description solve-inertia [--write] [--data FILE] solve the free inertia values (print or store)
    phantom-description teleop --slave panda|ur5 --duration S [--csv FILE] [--html FILE] [--hand FILE.csv]
                               [--torque-limit peak|continuous|thermal] [--orientation] [--delay S]
                               [--passivity none|tdpa]
    phantom-description identify DATA.csv [...] --out params.toml  identify your device (docs/identification.md)
    phantom-description generate --params params.toml --output my_premium.urdf [--mjcf my_premium.xml]
    phantom-description run --backend sim|openhaptics [--library PATH] --controller gravity|wall --duration S
                            [--csv FILE]   the servo loop on the plant or a real device (docs/hardware.md)

Exit codes (:data:`EXIT_CODES`, the one table): 0 success, 1 a check failed, 2 bad input (the error in one
line on stderr, no traceback).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .errors import CheckFailed

__all__ = ["main", "run_report", "build_parser", "EXIT_CODES", "exit_code", "run_command"]

PROG = "phantom-description"


#: Errors -> exit codes, first match wins: a failed check 1 (phantom_pin.errors.CheckFailed); bad input 2
#: (ValueError and TypeError: bad arguments or file contents, every PhantomError but CheckFailed included;
#: OSError: a path that cannot be read or written; MemoryError: input too large to hold); success 0.
EXIT_CODES: tuple[tuple[type[BaseException], int], ...] = (
    (CheckFailed, 1),
    (ValueError, 2),
    (TypeError, 2),
    (OSError, 2),
    (MemoryError, 2),
)
EXIT_OK, EXIT_CHECK_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def exit_code(error: BaseException) -> int | None:
    """The exit code of ``error`` from :data:`EXIT_CODES`, or None for an error that is a bug (re-raised)."""
    for cls, code in EXIT_CODES:
        if isinstance(error, cls):
            return code
    return None


def _one_line(error: BaseException) -> str:
    """The error's message on one line (an OSError's without the '[Errno N]' of its str, with its file)."""
    if isinstance(error, OSError) and error.strerror:
        names = [f for f in (error.filename, error.filename2) if f is not None]
        text = error.strerror + "".join(f": {f}" for f in names)
    else:
        text = str(error) or type(error).__name__
    return " ".join(text.split())


def _cmd_generate(args: argparse.Namespace) -> int:
    from phantom_description.files import write_outputs
    from phantom_description.generate import (
        gimbal_mjcf_output,
        mjcf_file_problems,
        mjcf_outputs,
        urdf_file_problems,
        urdf_output,
        xacro_file_problems,
        xacro_outputs,
    )

    gimbal, mass = args.gimbal, args.gimbal_mass
    if mass is not None and not gimbal:
        raise ValueError("--gimbal-mass KG is the stylus gimbal's mass: it needs --gimbal")
    if args.mjcf is not None and args.params is None and not (gimbal and args.output is not None):
        raise ValueError("--mjcf FILE writes the MJCF of a device of your own: it needs --params params.toml, or "
                         "--gimbal with --output FILE")
    if args.params is not None:
        from .identification.cli import generate_from_params

        return generate_from_params(args)
    if mass is not None and args.output is None:
        raise ValueError(f"--gimbal-mass {mass:g} makes a device of your own: give its URDF file with --output FILE "
                         "(and --mjcf FILE for its MJCF); the committed gimbal variant keeps the token mass")
    if args.mjcf is not None and Path(args.mjcf).resolve() == Path(args.output).resolve():
        raise ValueError("--mjcf and --output name the same file")
    # the committed files (no --output, no --prefix): the arm and its gimbal variant, or with --gimbal the variant
    committed = args.output is None and not args.prefix
    variants = [True] if gimbal else [False, True] if committed else [False]
    if args.check:
        problems = xacro_file_problems() if committed else []
        for g in variants:
            problems += urdf_file_problems(args.output, prefix=args.prefix, gimbal=g, gimbal_mass=mass)
            problems += mjcf_file_problems(gimbal=g) if committed else []
        if args.mjcf is not None:
            from phantom_description.mjcf_writer import generate_mjcf

            text = generate_mjcf(gimbal=True, gimbal_mass=mass)
            if not args.mjcf.is_file() or args.mjcf.read_text(encoding="utf-8") != text:
                problems.append(f"{args.mjcf}" + ("" if args.mjcf.is_file() else " (missing)"))
        for p in problems:
            print(f"stale: {p}", file=sys.stderr)
        if problems:
            again = " ".join(["phantom-description generate"] + (["--gimbal"] if gimbal else [])
                             + ([f"--gimbal-mass {mass:g}"] if mass is not None else [])
                             + ([f"--output {args.output}"] if args.output else [])
                             + ([f"--mjcf {args.mjcf}"] if args.mjcf else [])
                             + ([f"--prefix {args.prefix}"] if args.prefix else []))
            print(f"run `{again}`" + (" and commit the result" if committed else ""), file=sys.stderr)
            return EXIT_CHECK_FAILED
        what = "URDF, xacro and MJCF" if committed else "URDF and MJCF" if args.mjcf is not None else "URDF"
        print(f"{what} up to date" if not gimbal or not committed else f"gimbal variant's {what} up to date")
        return EXIT_OK
    t0 = time.perf_counter()
    outputs = xacro_outputs() if committed else []
    for g in variants:
        outputs.append(urdf_output(args.output, prefix=args.prefix, gimbal=g, gimbal_mass=mass))
        outputs += mjcf_outputs(gimbal=g) if committed else []
    if args.mjcf is not None:
        outputs.append(gimbal_mjcf_output(args.mjcf, gimbal_mass=mass))
    paths = write_outputs(outputs)  # every target checked first; nothing new if one fails
    print(f"wrote {', '.join(map(str, paths))} in {1e3 * (time.perf_counter() - t0):.1f} ms")
    return EXIT_OK


def _cmd_show(args: argparse.Namespace) -> int:
    from .viz import show

    return show(args.html, args.theta, args.trajectory)


def run_report(html: str | Path = "phantom_premium_1_5.html", samples: int = 10000) -> int:
    """The main job, ``phantom-description report``: generate (or, from a wheel, check) the URDF, validate it
    against the paper (phantom_pin.validation), export the pose page; print a report.

    Returns 0 if every check is within :data:`phantom_pin.validation.TOLERANCE` and the page was written, 1
    otherwise.
    """
    from phantom_description.files import check_output_path
    from phantom_description.generate import urdf_file_problems, write_urdf
    from phantom_description.paths import PACKAGE_PATH

    from .validation import TOLERANCE, check_samples, validate
    from .viz import show

    samples = check_samples(samples)  # every argument before anything is written
    html = check_output_path(html)
    print("PHANToM Premium 1.5: main job")
    t0 = time.perf_counter()
    if (PACKAGE_PATH / "pyproject.toml").is_file():
        path = write_urdf()
        print(f"  URDF generated: {path} ({1e3 * (time.perf_counter() - t0):.0f} ms)")
    else:
        stale = urdf_file_problems()
        print(f"  URDF shipped with the package: {'up to date' if not stale else 'STALE: ' + ', '.join(stale)}")
        if stale:
            return EXIT_CHECK_FAILED
    t0 = time.perf_counter()
    errors = validate(samples)
    print(f"  validation against the paper at {samples} random states inside the limits "
          f"({time.perf_counter() - t0:.1f} s); relative errors:")
    ok = True
    for name, err in errors.items():
        flag = "ok" if err <= TOLERANCE else "FAIL"
        ok &= err <= TOLERANCE
        print(f"    {name:<36s} {err:9.1e}  {flag}")
    print("  page (phantom-description show):", end=" ", flush=True)
    shown = run_command("report", show, str(html))  # an error names the command the user typed
    print("  result:", "all checks passed" if ok and shown == 0 else "SOME CHECKS FAILED")
    return EXIT_OK if ok and shown == 0 else EXIT_CHECK_FAILED


def _cmd_report(args: argparse.Namespace) -> int:
    return run_report(html=args.html, samples=args.samples)


def _cmd_solve_inertia(args: argparse.Namespace) -> int:
    from phantom_description.inertia_solve import run

    return run(args)


def _cmd_identify(args: argparse.Namespace) -> int:
    from .identification.cli import identify_cli

    return identify_cli(args)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line usage error (exit code 2, as every bad input)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {' '.join(message.split())} (see {PROG} --help)\n")


def _cmd_teleop(args: argparse.Namespace) -> int:
    from .teleoperation import teleop_cli

    return teleop_cli(args.slave, args.duration, args.csv, args.html, args.hand, args.torque_limit,
                      orientation=args.orientation, delay=args.delay,
                      passivity=None if args.passivity == "none" else args.passivity)


def _cmd_run(args: argparse.Namespace) -> int:
    from .hardware.cli import run_cli

    return run_cli(args.backend, args.library, args.controller, args.duration, args.csv, args.rate,
                   args.device_name, args.fast, args.update_calibration, args.limit)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description=__doc__.split("\n\n")[0].replace("``", ""),
                     epilog="exit codes: 0 success, 1 a check failed, 2 bad input (one line on stderr). "
                            "Each command's options: phantom-description COMMAND --help.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    g = sub.add_parser("generate", help="write the URDF and the MJCF from the data file (or --check they are up to date)")
    g.add_argument("--check", action="store_true",
                   help="exit 1 if the committed or shipped URDF or MJCF (or the --output / --prefix URDF) is stale")
    g.add_argument("--output", type=Path, default=None, help="URDF file to write (default: urdf/ of the checkout)")
    g.add_argument("--params", type=Path, default=None,
                   help="params.toml of `identify`: write the URDF of that device (needs --output)")
    g.add_argument("--mjcf", type=Path, default=None,
                   help="with --params, or --gimbal and --output: also write that device's MJCF to this file")
    g.add_argument("--prefix", default="", help="put PREFIX before every link, joint and frame name (e.g. left_; "
                   "default output: ./PREFIXphantom_premium_1_5.urdf)")
    g.add_argument("--gimbal", action="store_true",
                   help="the gimbal variant: passive yaw_joint, pitch_joint, roll_joint at the tool point (default "
                        "output: urdf/phantom_premium_1_5_gimbal.urdf and mjcf/phantom_premium_1_5_gimbal.xml)")
    g.add_argument("--gimbal-mass", type=float, default=None, metavar="KG",
                   help="with --gimbal and --output: the gimbal's mass on the stylus, its centre of mass at the axes' "
                        "intersection (default: a token mass, Table 2 unchanged)")
    g.set_defaults(func=_cmd_generate)
    s = sub.add_parser("show", help="export a self-contained HTML page of the arm")
    s.add_argument("--html", required=True, help="output HTML file")
    group = s.add_mutually_exclusive_group()
    group.add_argument("--theta", nargs=3, type=float, metavar=("T1", "T2", "T3"),
                       help="pose in the paper's angles [rad] (default: zero configuration)")
    group.add_argument("--trajectory", help="'workspace' (a 10 s sweep) or a CSV file: time,theta1,theta2,theta3")
    s.set_defaults(func=_cmd_show)
    r = sub.add_parser("report", help="main job: generate the URDF, validate it against the paper, export a page")
    r.add_argument("--html", default="phantom_premium_1_5.html", help="page to export (default: %(default)s)")
    r.add_argument("--samples", type=int, default=10000, help="random states for the validation (default: %(default)s)")
    r.set_defaults(func=_cmd_report)
    from phantom_description.inertia_solve import add_arguments

    i = sub.add_parser("solve-inertia", help="solve the 13 free inertia values closest to the prior (print or --write)")
    add_arguments(i)
    i.set_defaults(func=_cmd_solve_inertia)
    t = sub.add_parser("teleop", help="teleoperation: the Premium 1.5 drives a slave arm and feels its contact (1 kHz)")
    t.add_argument("--slave", choices=("panda", "ur5"), default="panda", help="slave arm (default: %(default)s)")
    t.add_argument("--duration", type=float, default=6.0, help="simulated time [s] (default: %(default)s)")
    t.add_argument("--csv", default=None, help="write the sampled loop to this CSV")
    t.add_argument("--html", default=None, help="write the animated page of master and slave")
    t.add_argument("--hand", default=None, help="replay a recorded master trajectory (CSV: time,master_x,master_y,"
                   "master_z[,clutch][,master_qw,master_qx,master_qy,master_qz]) instead of the scripted hand")
    t.add_argument("--torque-limit", choices=("peak", "continuous", "thermal"), default="peak",
                   help="the master's motor limit; 'thermal' models the windings' heat and adds their temperatures "
                        "to the CSV (docs/control.md; default: %(default)s)")
    t.add_argument("--orientation", action="store_true",
                   help="the stylus's orientation (its gimbal) drives the slave's end effector through the clutch; "
                        "the CSV gains master_qw..qz, slave_qw..qz")
    t.add_argument("--delay", type=float, default=0.0, help="added one-way transport delay of both channels [s], a "
                   "multiple of 1 ms (default: %(default)s)")
    t.add_argument("--passivity", choices=("none", "tdpa"), default="none", help="time-domain passivity observer and "
                   "controller at both ports of the channel (default: %(default)s)")
    t.set_defaults(func=_cmd_teleop)
    d = sub.add_parser("identify", help="identify the base parameters (and the friction) from measurement records "
                       "(docs/identification.md)")
    from .identification.cli import add_identify_arguments

    add_identify_arguments(d)
    d.set_defaults(func=_cmd_identify)
    u = sub.add_parser("run", help="the servo loop with safety: gravity compensation or a wall on the simulated "
                       "device or a real one through OpenHaptics (docs/hardware.md)")
    u.add_argument("--backend", choices=("sim", "openhaptics"), default="sim", help="device (default: %(default)s)")
    u.add_argument("--library", default=None, help="path to OpenHaptics' libHD (default: the system's libHD.so)")
    u.add_argument("--device-name", default=None, help="OpenHaptics device name (default: the first device)")
    u.add_argument("--controller", choices=("gravity", "wall"), default="gravity",
                   help="gravity compensation, or it and a floor 10 mm below the start (default: %(default)s)")
    u.add_argument("--duration", type=float, default=2.0, help="run time [s] (default: %(default)s)")
    u.add_argument("--rate", type=float, default=1000.0, help="servo rate [Hz] (default: %(default)s)")
    u.add_argument("--csv", default=None, help="write the record to this CSV (also an `identify` input)")
    u.add_argument("--fast", action="store_true", help="sim: as fast as possible instead of real time")
    u.add_argument("--update-calibration", action="store_true",
                   help="openhaptics: the arm is in its reset position; update the encoder calibration first")
    u.add_argument("--limit", choices=("continuous", "peak", "thermal"), default="continuous",
                   help="per-motor clamp: the continuous torque, the peak, or the thermal limit of the motors' heat "
                        "model (docs/control.md; default: %(default)s)")
    u.set_defaults(func=_cmd_run)
    return parser


def run_command(command: str, func, *args, **kwargs) -> int:
    """``func(*args, **kwargs)`` as the subcommand ``command``: its return code, or the code of its error
    from :data:`EXIT_CODES` with the message in one line on stderr (errors not in the table propagate)."""
    try:
        return int(func(*args, **kwargs))
    except Exception as e:  # noqa: BLE001 - mapped through the one table, bugs re-raised
        code = exit_code(e)
        if code is None:
            raise
        print(f"{PROG} {command}: {'check failed' if code == 1 else 'error'}: {_one_line(e)}", file=sys.stderr)
        return code


def main(argv: list[str] | None = None) -> int:
    """Run the command; exit codes from :data:`EXIT_CODES` (argparse's own usage errors also exit 2)."""
    args = build_parser().parse_args(argv)
    return run_command(args.command, args.func, args)


if __name__ == "__main__":
    raise SystemExit(main())
