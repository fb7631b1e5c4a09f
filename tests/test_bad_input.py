"""Bad input, table-driven, across the API and the command line (issue 13).

Every case states the exception type (or exit code) and a regular expression its message must match: the
message names the argument, the bad value and what is expected. The vocabulary (docs/conventions.md):
ValueError / TypeError subclasses for values (ArgumentTypeError is both), OSError for paths; the command
line exits 0 / 1 (check failed) / 2 (bad input) with one line on stderr and no traceback.

The crash and hang cases of the issue (a thread count that segfaulted Pinocchio, a URDF whose comment made
the pre-check quadratic, a trajectory asking for 3e7 frames, /dev/zero as a CSV, a writer killed mid-write)
run in subprocesses with time limits: a limit is a hang guard, not a speed assertion.
"""

from __future__ import annotations

import os
import re
import signal
import stat
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

from phantom_description.errors import ArgumentTypeError, DeviceDataError, JointLimitError, URDFError
from phantom_description.paths import URDF_PATH

Z = np.zeros(3)
HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
#: Time limit of each subprocess [s]: each needs a few seconds; a hang (or the quadratic pre-check of
#: before, 17 s on 32 MB, several times that on this shared machine) runs into it.
SUBPROCESS_LIMIT = 120


@dataclass(frozen=True)
class Case:
    id: str
    call: Callable[[Any], Any]
    error: type[BaseException] | tuple[type[BaseException], ...]
    match: str


# --- bad files, built once -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    import phantom_pin as pp

    tmp = tmp_path_factory.mktemp("bad")
    urdf = URDF_PATH.read_text(encoding="utf-8")
    # The turret's inertial (the frame links before it carry explicit massless ones).
    head, turret = urdf.split('<link name="turret">', 1)
    head += '<link name="turret">'
    mass = re.search(r'<mass value="[^"]+"', turret).group(0)
    inertia = re.search(r"<inertia [^>]*/>", turret).group(0)

    def in_turret(old: str, new: str) -> str:
        return head + turret.replace(old, new, 1)

    files = {
        "urdf_nan_mass": in_turret(mass, '<mass value="nan"'),
        "urdf_neg_mass": in_turret(mass, '<mass value="-5"'),
        "urdf_not_psd": in_turret(inertia, '<inertia ixx="-1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>'),
        "urdf_triangle": in_turret(inertia, '<inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="3e-3"/>'),
        "urdf_bad_axis": urdf.replace('<axis xyz="', '<axis xyz="nan ', 1),
        "urdf_zero_axis": re.sub(r'<axis xyz="[^"]+"', '<axis xyz="0 0 0"', urdf, count=1),
        "urdf_word_mass": in_turret(mass, '<mass value="heavy"'),
        "urdf_not_xml": urdf.replace("</robot>", ""),
        "urdf_wrong_root": "<sdf version='1.6'></sdf>",
        "urdf_empty": "",
        "urdf_missing_parent": re.sub(r'<parent link="[^"]+"', '<parent link="nowhere"', urdf, count=1),
        "urdf_duplicate_link": urdf.replace('<link name="turret">', '<link name="base_link">', 1),
    }
    paths = {}
    for k, text in files.items():
        paths[k] = tmp / f"{k}.urdf"
        paths[k].write_text(text, encoding="utf-8")
    from phantom_description.device_data import load_device_data

    toml = Path(load_device_data().path).read_text(encoding="utf-8")
    l1 = 'l1 = { value = 0.215, unit = "m"'
    lim = 'theta1_deg = { value = [-40.0, 40.0], unit = "deg"'
    data = {
        "data_l1_huge": toml.replace(l1, 'l1 = { value = 1e300, unit = "m"', 1),
        "data_l1_kg": toml.replace(l1, 'l1 = { value = 0.215, unit = "kg"', 1),
        "data_l1_furlong": toml.replace(l1, 'l1 = { value = 0.215, unit = "furlong"', 1),
        "data_limit_rad": toml.replace(lim, 'theta1_deg = { value = [-40.0, 40.0], unit = "rad"', 1),
        "data_not_toml": "l1 = = 3",
        "data_table2_unit": toml.replace('units = ["kg m^2",', 'units = ["kg",', 1),
    }
    for k, text in data.items():
        paths[k] = tmp / f"{k}.toml"
        paths[k].write_text(text, encoding="utf-8")
    paths["data_mm"] = tmp / "data_mm.toml"  # a convertible unit is converted, not refused (edge case)
    paths["data_mm"].write_text(toml.replace(l1, 'l1 = { value = 215.0, unit = "mm"', 1), encoding="utf-8")
    csvs = {
        "csv_binary": b"time,theta1,theta2,theta3\n\x00\x01\x02\xff\xfe",
        "csv_latin1": "time,theta1,theta2,theta3\n0,0,0,0\n1,0,0,0 \xb0\n".encode("latin-1"),
        "csv_empty": b"",
        "csv_header": b"t,a,b,c\n0,0,0,0\n1,0,0,0\n",
        "csv_word": b"time,theta1,theta2,theta3\n0,0,0,0\n1,zero,0,0\n",
        "csv_one_row": b"time,theta1,theta2,theta3\n0,0,0,0\n",
        "csv_backwards": b"time,theta1,theta2,theta3\n0,0,0,0\n0,0,0,0\n",
        "csv_degrees": b"time,theta1,theta2,theta3\n0,0,0,0\n1,30,0,0\n",
        "csv_nan": b"time,theta1,theta2,theta3\n0,0,0,0\n1,nan,0,0\n",
        "csv_fields": b"time,theta1,theta2,theta3\n0,0,0,0\n1,0,0\n",
        "csv_long": b"time,theta1,theta2,theta3\n0,0,0,0\n1e6,0.1,0.1,0.1\n",
        "csv_bom": "\ufefftime,theta1,theta2,theta3\n0,0,0,0\n1,0.1,0.1,0.1\n".encode("utf-8"),
    }
    for k, raw in csvs.items():
        paths[k] = tmp / f"{k}.csv"
        paths[k].write_bytes(raw)

    class Env:
        pass

    e = Env()
    e.model, e.tmp, e.p = pp.load(), tmp, paths
    return e


def _sim(**kw):
    from phantom_pin.simulation import simulate

    def call(e):
        args = dict(model=e.model, theta0=Z, dtheta0=Z, duration=0.01, dt=0.001)
        args.update(kw)
        return simulate(**args)
    return call


def _cf(name, *args, **kw):
    def call(e):
        from phantom_pin import closed_form as cf

        return getattr(cf, name)(*args, **kw)
    return call


def _csv(key):
    def call(e):
        from phantom_pin.viz.trajectory import load_trajectory_csv

        return load_trajectory_csv(e.p[key])
    return call


def _setattr(attr, value):
    def call(e):
        import phantom_pin as pp

        m = pp.load() if attr != "limits" else e.model
        setattr(m, attr, value)
    return call


V, T, O = ValueError, (TypeError, ValueError), OSError
A = ArgumentTypeError
API_CASES: list[Case] = [
    # --- model: angles, speeds, accelerations, torques -------------------------------------------------------
    Case("theta None", lambda e: e.model.gravity(None), A, r"theta must be a real array.*NoneType"),
    Case("theta string", lambda e: e.model.gravity("abc"), A, r"theta .*str 'abc'"),
    Case("theta bool scalar", lambda e: e.model.gravity(True), A, r"theta .*bool"),
    Case("theta bool inside", lambda e: e.model.gravity([True, 0, 0]), A, r"theta .*element True"),
    Case("theta None inside", lambda e: e.model.gravity([0, None, 0]), A, r"theta .*element None"),
    Case("theta bool array", lambda e: e.model.gravity(np.array([True, False, True])), A, r"theta .*booleans"),
    Case("theta complex", lambda e: e.model.gravity(np.array([1j, 0, 0])), A, r"theta .*complex"),
    Case("theta dict", lambda e: e.model.gravity({"a": 1}), T, r"theta"),
    Case("theta short", lambda e: e.model.gravity([0, 0]), V, r"theta must have shape \(3,\), got \(2,\)"),
    Case("theta 2-D", lambda e: e.model.gravity([[0, 0, 0]]), V, r"theta must have shape \(3,\), got \(1, 3\)"),
    Case("theta ragged", lambda e: e.model.gravity([[0, 0], [0]]), T, r"theta"),
    Case("theta NaN", lambda e: e.model.gravity([np.nan, 0, 0]), V, r"theta must be finite.*nan"),
    Case("theta inf", lambda e: e.model.gravity(np.array([0, np.inf, 0])), V, r"theta must be finite.*inf"),
    Case("theta huge, limits ignored", lambda e: _ignore(e).gravity(np.array([1e300, 0, 0])), V,
         r"theta has \|theta\| = 1e\+300 rad .*bound 1000 rad"),
    Case("theta degrees", lambda e: e.model.gravity([30.0, 0, 0]), JointLimitError,
         r"theta1 = 30 rad .*degrees given for radians\? 30 deg = 0.523599 rad"),
    Case("theta outside limits", lambda e: e.model.gravity([0, 1.0, 0]), JointLimitError,
         r"theta2 = 1 rad \(57.30 deg\) is outside the joint limits"),
    Case("parallelogram", lambda e: _outer(e).gravity([0, -0.5, 0.6]), JointLimitError, r"theta2 - theta3 .*parallelogram"),
    Case("dtheta huge", lambda e: e.model.inverse_dynamics(Z, np.array([1e300, 0, 0]), Z), V,
         r"dtheta has \|dtheta\| = 1e\+300 rad/s .*bound 10000 rad/s"),
    Case("ddtheta huge", lambda e: e.model.inverse_dynamics(Z, Z, np.array([0, 0, -1e200])), V, r"ddtheta .*1e\+200"),
    Case("tau huge", lambda e: e.model.forward_dynamics(Z, Z, np.array([1e308, 0, 0])), V, r"tau has \|tau\| = 1e\+308 N m"),
    Case("tau NaN", lambda e: e.model.forward_dynamics(Z, Z, [0, 0, np.nan]), V, r"tau must be finite"),
    Case("dtheta None inside", lambda e: e.model.coriolis_matrix(Z, [0, None, 0]), A, r"dtheta .*None"),
    # --- model: options ------------------------------------------------------------------------------------------
    Case("friction None", lambda e: e.model.inverse_dynamics(Z, Z, Z, friction=None), A,
         r"friction must be False, True or 'smooth', got NoneType None"),
    Case("fast friction None", lambda e: e.model.fast.inverse_dynamics(Z, Z, Z, friction=None), A,
         r"friction must be False, True or 'smooth'"),
    Case("friction 'exact'", lambda e: e.model.inverse_dynamics(Z, Z, Z, friction="exact"), V, r"friction .*'exact'"),
    Case("friction 'no'", lambda e: e.model.forward_dynamics(Z, Z, Z, friction="no"), V, r"friction .*'no'"),
    Case("friction 1", lambda e: e.model.inverse_dynamics(Z, Z, Z, friction=1), A, r"friction .*int 1"),
    Case("fast friction 'viscous'", lambda e: e.model.fast.forward_dynamics(Z, Z, Z, "viscous"), V, r"friction"),
    Case("smooth 'no'", lambda e: e.model.friction(Z, smooth="no"), A, r"smooth must be True or False, got str 'no'"),
    Case("smooth None", lambda e: e.model.friction_model.torque(Z, smooth=None), A, r"smooth must be True or False"),
    Case("jacobian kind", lambda e: e.model.jacobian(Z, kind="world"), V, r"kind must be 'spatial' or 'body', got 'world'"),
    Case("limits policy", lambda e: setattr(e.model, "limits", "clip"), V, r"limits must be one of .*'clip'"),
    Case("limits policy list", lambda e: setattr(e.model, "limits", ["raise"]), V, r"limits must be one of"),
    Case("theta_limits degrees", _setattr("theta_limits", [[-40, 40], [-25, 45], [-5, 30]]), V,
         r"theta_limits .*within a full turn.*degrees given for radians"),
    Case("theta_limits shape", _setattr("theta_limits", [[-0.5, 0.5]]), V, r"theta_limits must be a finite \(3, 2\)"),
    Case("theta_limits decreasing", _setattr("theta_limits", [[0.5, -0.5]] * 3), V, r"theta_limits .*increasing"),
    Case("theta_limits None inside", _setattr("theta_limits", [[None, 0.5]] * 3), A, r"theta_limits .*None"),
    Case("parallelogram_limits degrees", _setattr("parallelogram_limits", [-55, 65]), V,
         r"parallelogram_limits .*full turn"),
    Case("num_threads string", lambda e: e.model.inverse_dynamics_batch([Z], [Z], [Z], num_threads="x"), A,
         r"num_threads must be a positive integer, got str 'x'"),
    Case("num_threads 0", lambda e: e.model.inverse_dynamics_batch([Z], [Z], [Z], num_threads=0), V,
         r"num_threads must be a positive integer, got 0"),
    Case("num_threads float", lambda e: e.model.inverse_dynamics_batch([Z], [Z], [Z], num_threads=2.5), A,
         r"num_threads .*float 2.5"),
    Case("num_threads bool", lambda e: e.model.inverse_dynamics_batch([Z], [Z], [Z], num_threads=True), A,
         r"num_threads .*bool"),
    Case("batch shapes", lambda e: e.model.inverse_dynamics_batch([Z, Z], [Z], [Z]), V, r"same shape"),
    Case("batch single state", lambda e: e.model.inverse_dynamics_batch(Z, Z, Z), V, r"theta must have shape \(N, 3\)"),
    # --- model: loading --------------------------------------------------------------------------------------------
    Case("urdf directory", lambda e: _load(e.tmp), IsADirectoryError, r"URDF .*: it is a directory, expected a file"),
    Case("urdf missing", lambda e: _load(e.tmp / "none.urdf"), FileNotFoundError, r"URDF not found: .*none.urdf"),
    Case("urdf number", lambda e: _load(123), A, r"urdf_path must be a path .*int"),
    Case("urdf NaN mass", lambda e: _load(e.p["urdf_nan_mass"]), URDFError, r"link 'turret': mass value='nan' must be finite"),
    Case("urdf negative mass", lambda e: _load(e.p["urdf_neg_mass"]), URDFError, r"link 'turret': mass -5 kg is negative"),
    Case("urdf word mass", lambda e: _load(e.p["urdf_word_mass"]), URDFError, r"mass value='heavy' must be 1 number"),
    Case("urdf not PSD", lambda e: _load(e.p["urdf_not_psd"]), URDFError, r"link 'turret': inertia matrix is not positive"),
    Case("urdf triangle", lambda e: _load(e.p["urdf_triangle"]), URDFError, r"link 'turret': .*triangle inequality"),
    Case("urdf NaN axis", lambda e: _load(e.p["urdf_bad_axis"]), URDFError, r"joint '\w+': axis xyz='nan"),
    Case("urdf zero axis", lambda e: _load(e.p["urdf_zero_axis"]), URDFError, r"joint '\w+': axis is the zero vector"),
    Case("urdf not XML", lambda e: _load(e.p["urdf_not_xml"]), URDFError, r"not well-formed XML"),
    Case("urdf wrong root", lambda e: _load(e.p["urdf_wrong_root"]), URDFError, r"root element <sdf>, expected <robot>"),
    Case("urdf empty", lambda e: _load(e.p["urdf_empty"]), URDFError, r"not well-formed XML"),
    # urdfdom's own complaints (printed on stderr by the C++ library) end up in the error message:
    Case("urdf missing parent", lambda e: _load(e.p["urdf_missing_parent"]), URDFError,
         r"Pinocchio could not load URDF .*the library said: .*parent link \[nowhere\] of joint .* not found"),
    Case("urdf duplicate link", lambda e: _load(e.p["urdf_duplicate_link"]), URDFError,
         r"the library said: .*link 'base_link' is not unique"),
    Case("data missing", lambda e: _load(None, data=e.tmp / "none.toml"), DeviceDataError, r"device data file .*none.toml: it does not exist"),
    Case("data directory", lambda e: _load(None, data=e.tmp), DeviceDataError, r"is a directory"),
    Case("data not TOML", lambda e: _load(None, data=e.p["data_not_toml"]), DeviceDataError, r"not valid TOML"),
    Case("data l1 1e300", lambda e: _load(None, data=e.p["data_l1_huge"]), DeviceDataError,
         r"'lengths.default.l1' = 1e\+300 m is beyond the plausible magnitude 10 m"),
    Case("data l1 in kg", lambda e: _load(None, data=e.p["data_l1_kg"]), DeviceDataError,
         r"'lengths.default.l1.unit' has unit 'kg', expected a unit of 'm'"),
    Case("data unknown unit", lambda e: _load(None, data=e.p["data_l1_furlong"]), DeviceDataError,
         r"unknown unit 'furlong'"),
    Case("data limit rad", lambda e: _load(None, data=e.p["data_limit_rad"]), DeviceDataError,
         r"'limits.theta1_deg' = -40 rad .*full turn.*deg vs rad"),
    Case("data table2 unit", lambda e: _load(None, data=e.p["data_table2_unit"]), DeviceDataError,
         r"table2.units\[0\] \(pi1\).*'kg m\^2'"),
    Case("velocity_scale bool", lambda e: _load(None, velocity_scale=True), A, r"velocity_scale .*bool"),
    Case("velocity_scale 0", lambda e: _load(None, velocity_scale=0.0), V, r"velocity_scale must be a positive"),
    Case("velocity_scale string", lambda e: _load(None, velocity_scale="x"), A, r"velocity_scale .*str"),
    # --- closed form, inverse kinematics ---------------------------------------------------------------------
    Case("l1 True", _cf("forward_kinematics", Z, l1=True), A, r"l1 must be a positive finite length .*bool True"),
    Case("l1 string", _cf("forward_kinematics", Z, l1="0.2"), A, r"l1 .*str"),
    Case("l1 negative", _cf("forward_kinematics", Z, l1=-0.2), V, r"l1 must be a positive finite length .*-0.2"),
    Case("l2 in mm", _cf("forward_kinematics", Z, l2=170.0), V, r"l2 .*up to 10 m, got 170"),
    Case("lengths name", _cf("forward_kinematics", Z, lengths="nope"), DeviceDataError, r"unknown length set 'nope'"),
    Case("lengths and l1", _cf("forward_kinematics", Z, l1=0.2, lengths="cad"), V, r"not both"),
    Case("cf theta bool", _cf("mass_matrix", [True, 0.0, 0.0]), A, r"theta .*True"),
    Case("cf theta huge", _cf("mass_matrix", [0, 1e300, 0]), V, r"theta has \|theta\| = 1e\+300"),
    Case("cf dtheta huge", _cf("inverse_dynamics", Z, [1e300, 0, 0], Z), V, r"dtheta has \|dtheta\|"),
    Case("cf broadcast", _cf("inverse_dynamics", np.zeros((2, 3)), np.zeros((3, 3)), Z), V, r"shapes do not broadcast"),
    Case("pi short", _cf("mass_matrix", Z, pi=np.zeros(12)), V, r"pi must have shape \(18,\)"),
    Case("pi bool", _cf("mass_matrix", Z, pi=True), A, r"pi .*bool"),
    Case("pi NaN", _cf("gravity", Z, pi=np.r_[np.zeros(17), np.nan]), V, r"pi must be finite"),
    Case("ik tol 1e3", _cf("inverse_kinematics", [0.0, 0.0, 0.0], tol=1e3), V, r"tol must be in \[0, 0.001\] rad, got 1000"),
    Case("ik tol negative", _cf("inverse_kinematics", [0.0, 0.0, 0.0], tol=-1e-9), V, r"tol must be in"),
    Case("ik tol bool", _cf("inverse_kinematics", [0.0, 0.0, 0.0], tol=True), A, r"tol must be a non-negative number"),
    Case("ik limits degrees", _cf("inverse_kinematics", [0.0, 0.0, 0.0], theta_limits=[[-40, 40], [-25, 45], [-5, 30]]),
         V, r"theta_limits .*degrees given for radians"),
    Case("ik unreachable", _cf("inverse_kinematics", [0.0, 1.0, 0.0]), V, r"unreachable"),
    Case("ik outside limits", lambda e: _ik_outside(), JointLimitError, r"no inverse-kinematics branch inside the joint limits"),
    Case("ik p None", _cf("inverse_kinematics", None), A, r"p must be a real array"),
    # --- friction ----------------------------------------------------------------------------------------------
    Case("coulomb negative", lambda e: _friction(coulomb=[-0.1, 0, 0]), V, r"Coulomb friction .* >= 0"),
    Case("viscous short", lambda e: _friction(viscous=[0, 0]), V, r"coulomb and viscous must be finite vectors of 3"),
    Case("torque None", lambda e: e.model.friction_model.torque(None), A, r"dtheta"),
    Case("power bool", lambda e: e.model.friction_model.power([True, 0, 0]), A, r"dtheta .*True"),
    # --- simulation --------------------------------------------------------------------------------------------
    Case("sim dt 0", _sim(dt=0.0), V, r"dt must be a positive finite time step \[s\], got 0.0"),
    Case("sim dt bool", _sim(dt=True), A, r"dt must be a number of seconds, got bool"),
    Case("sim dt string", _sim(dt="1ms"), A, r"dt must be a number of seconds, got str"),
    Case("sim duration NaN", _sim(duration=float("nan")), V, r"duration must be a non-negative finite time"),
    Case("sim too many steps", _sim(duration=1e6, dt=1e-3), V, r"1e\+09 steps, more than 1000000"),
    Case("sim steps overflow", _sim(duration=1e300, dt=1e-300), V, r"steps, more than"),
    Case("sim dt not dividing", _sim(duration=0.01, dt=0.003), V, r"does not divide"),
    Case("sim method", _sim(method="euler"), V, r"method must be one of .*'euler'"),
    Case("sim method None", _sim(method=None), V, r"method must be one of"),
    Case("sim friction None", _sim(friction=None), A, r"friction must be False, True or 'smooth'"),
    Case("sim zoh string", _sim(zero_order_hold="yes"), A, r"zero_order_hold must be True or False"),
    Case("sim tau NaN", _sim(tau=lambda t, th, dth: np.array([np.nan, 0, 0])), V, r"tau \(the controller \S*<lambda>\) returned a non-finite torque \[nan, 0.0, 0.0\] N m at t = 0 s"),
    Case("sim tau constant huge", _sim(tau=[1e300, 0, 0]), V, r"tau has \|tau\|"),
    Case("sim theta0 degrees", _sim(theta0=[30.0, 0, 0]), JointLimitError, r"degrees given for radians"),
    Case("sim model", _sim(model="phantom"), TypeError, r"model must be a PhantomModel .*got str"),
    # --- trajectories ------------------------------------------------------------------------------------------
    Case("csv missing", lambda e: _csv_path(e.tmp / "none.csv"), FileNotFoundError, r"cannot read trajectory CSV"),
    Case("csv directory", lambda e: _csv_path(e.tmp), IsADirectoryError, r"cannot read trajectory CSV .*: it is a directory"),
    Case("csv binary", _csv("csv_binary"), V, r"csv_binary.csv: binary data \(a NUL byte at offset 26\)"),
    Case("csv latin-1", _csv("csv_latin1"), V, r"csv_latin1.csv: not UTF-8 text \(byte 0xb0"),
    Case("csv empty", _csv("csv_empty"), V, r"csv_empty.csv: empty file, expected the header"),
    Case("csv header", _csv("csv_header"), V, r"missing column\(s\) time, theta1, theta2, theta3"),
    Case("csv word", _csv("csv_word"), V, r"csv_word.csv, line 3: not a number"),
    Case("csv one row", _csv("csv_one_row"), V, r"needs at least 2 samples, found 1"),
    Case("csv backwards", _csv("csv_backwards"), V, r"times must be strictly increasing: sample 1"),
    Case("csv degrees", _csv("csv_degrees"), JointLimitError, r"csv_degrees.csv: theta sample 1: theta1 = 30 rad .*degrees"),
    Case("csv NaN", _csv("csv_nan"), V, r"csv_nan.csv: theta sample 1 is not finite"),
    Case("csv fields", _csv("csv_fields"), V, r"line 3: 3 fields, the header has 4"),
    Case("csv 1e6 s", lambda e: _resample_file(e.p["csv_long"]), V, r"needs 3e\+07 frames, more than 100000"),
    Case("resample fps bool", lambda e: _resample(fps=True), V, r"fps must be a positive number, got bool"),
    Case("resample fps 0", lambda e: _resample(fps=0), V, r"fps must be a positive number up to 1000"),
    Case("sweep duration bool", lambda e: _sweep(duration=True), V, r"duration must be a positive number of seconds"),
    Case("sweep too long", lambda e: _sweep(duration=1e9), V, r"more than 100000"),
    Case("check_thetas None", lambda e: _check_thetas(None), V, r"theta must have shape|theta must be numbers"),
    # --- writing files -----------------------------------------------------------------------------------------
    Case("write into directory", lambda e: _write(e.tmp), IsADirectoryError, r"cannot write .*: it is a directory"),
    Case("write missing folder", lambda e: _write(e.tmp / "no" / "x.html"), FileNotFoundError, r"folder .* does not exist"),
    Case("urdf writer missing folder", lambda e: _write_urdf(e.tmp / "no" / "x.urdf"), FileNotFoundError, r"does not exist"),
    # --- base parameters, workspace, report --------------------------------------------------------------------
    Case("base_parameters short", lambda e: _bp(np.zeros(12)), V, r"pi must have shape \(18,\)"),
    Case("physical None inside", lambda e: _phys([None] * 12), A, r"pi must be a real vector"),
    Case("tool_points grid", lambda e: _tool_points(n=10**6), V, r"n = 1000000 is above the limit 500"),
    Case("tool_points l1 bool", lambda e: _tool_points(l1=True), A, r"l1 must be a non-negative number .*bool"),
    Case("sample_theta negative", lambda e: _sample(-1), V, r"n must be a positive integer .*-1"),
    Case("sample_theta float", lambda e: _sample(2.5), A, r"n must be a positive integer .*float"),
    Case("sample_theta rng", lambda e: _sample(3, rng=0), TypeError, r"rng must be a numpy.random.Generator"),
    Case("validate samples", lambda e: _validate(-5), V, r"samples must be a positive integer, got -5"),
    Case("validate samples bool", lambda e: _validate(True), A, r"samples must be a positive integer, got bool"),
    Case("validate samples huge", lambda e: _validate(10**9), V, r"samples = 1000000000 is above the limit 1000000"),
]


def _outer(e):
    import phantom_pin as pp

    m = pp.load()
    m.theta_limits = m.device_data.outer_theta_limits
    return m


def _ignore(e):
    e.model.limits = "ignore"
    return e.model


def _load(path, **kw):
    import phantom_pin as pp

    return pp.load(path, **kw)


def _friction(coulomb=(0.1, 0.1, 0.1), viscous=(0.0, 0.0, 0.0)):
    from phantom_pin.friction import JointFriction

    return JointFriction(coulomb=coulomb, viscous=viscous)


def _ik_outside():
    from phantom_pin import closed_form as cf

    p = cf.forward_kinematics(np.array([0.0, -0.6, 0.0]))[:3, 3]  # theta2 = -34 deg: below its -25 deg limit
    return cf.inverse_kinematics(p)


def _csv_path(path):
    from phantom_pin.viz.trajectory import load_trajectory_csv

    return load_trajectory_csv(path)


def _resample_file(path):
    from phantom_pin.viz.trajectory import load_trajectory_csv, resample

    return resample(*load_trajectory_csv(path), fps=30)


def _resample(fps):
    from phantom_pin.viz.trajectory import resample

    return resample(np.array([0.0, 1.0]), np.zeros((2, 3)), fps)


def _sweep(**kw):
    from phantom_pin.viz.trajectory import workspace_sweep

    return workspace_sweep(**kw)


def _check_thetas(x):
    from phantom_pin.viz.trajectory import check_thetas

    return check_thetas(x)


def _write(path):
    from phantom_description.files import atomic_write_text

    return atomic_write_text(path, "x")


def _write_urdf(path):
    from phantom_description.generate import write_urdf

    return write_urdf(path)


def _bp(pi):
    from phantom_description.base_parameters import base_parameters

    return base_parameters(pi)


def _phys(pi):
    from phantom_description.base_parameters import physical_combinations

    return physical_combinations(pi)


def _tool_points(n=5, l1=0.2):
    from phantom_description.device_data import load_device_data
    from phantom_description.workspace import tool_points

    d = load_device_data()
    return tool_points(d.theta_limits, d.parallelogram_limits, l1, 0.17, n)


def _sample(n, rng=None):
    from phantom_description.device_data import load_device_data
    from phantom_description.workspace import sample_theta

    d = load_device_data()
    return sample_theta(d.theta_limits, d.parallelogram_limits, n, np.random.default_rng(0) if rng is None else rng)


def _validate(n):
    from phantom_pin.validation import validate

    return validate(n)


@pytest.fixture()
def fresh(env):
    """Each case sees the default policy and limits (a case may change them)."""
    env.model.limits = "raise"
    yield env
    env.model.limits = "raise"


@pytest.mark.parametrize("case", API_CASES, ids=[c.id for c in API_CASES])
def test_api_bad_input(fresh, case):
    with pytest.raises(case.error) as info:
        case.call(fresh)
    err = info.value
    assert isinstance(err, (ValueError, TypeError, OSError)), f"{type(err).__name__} is outside the vocabulary"
    assert re.search(case.match, str(err)), f"message {str(err)!r} does not match {case.match!r}"


def test_api_edge_cases_accepted(env):
    """Edge inputs that are valid: a CSV with a byte-order mark, a data file in mm (converted), numpy bools as
    the friction option, an integer theta, a thread count above the cores (clamped with a warning)."""
    from phantom_description.device_data import load_device_data
    from phantom_pin.viz.trajectory import load_trajectory_csv

    times, thetas = load_trajectory_csv(env.p["csv_bom"])
    assert times.tolist() == [0.0, 1.0] and thetas[1].tolist() == [0.1, 0.1, 0.1]
    assert load_device_data(env.p["data_mm"]).lengths()["l1"] == pytest.approx(0.215, rel=1e-15)
    m = env.model
    np.testing.assert_array_equal(m.inverse_dynamics(Z, Z, Z, friction=np.True_), m.inverse_dynamics(Z, Z, Z, friction=True))
    np.testing.assert_array_equal(m.gravity([0, 0, 0]), m.gravity(Z))
    with pytest.warns(UserWarning, match=r"num_threads = 100000 is more than the \d+ cores"):
        tau = m.inverse_dynamics_batch(np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 3)), num_threads=100000)
    np.testing.assert_allclose(tau, np.tile(m.gravity(Z), (4, 1)), rtol=0, atol=1e-15)


def test_checked_face_is_finite_up_to_the_bounds(env):
    """Huge but finite inputs: at the bounds of phantom_description.checks (|theta| 1e3 rad, |dtheta| 1e4 rad/s,
    |ddtheta| 1e7 rad/s^2, |tau| 1e4 N m; limits ignored) every result of the checked face is finite (the largest
    is ~1e8, far from overflow); one step beyond, the input is refused (the cases above)."""
    import warnings

    from phantom_description.checks import MAX_ACCELERATION, MAX_ANGLE, MAX_SPEED, MAX_TORQUE

    m = env.model
    m.limits = "ignore"
    rng = np.random.default_rng(13)
    near = lambda b: rng.choice([-1.0, 1.0], 3) * b * rng.uniform(0.5, 1.0, 3)  # noqa: E731
    worst = 0.0
    try:
        for _ in range(300):
            th, dth, dd, tau = near(MAX_ANGLE), near(MAX_SPEED), near(MAX_ACCELERATION), near(MAX_TORQUE)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # friction's dissipative-range warning
                outs = [m.inverse_dynamics(th, dth, dd, friction=f) for f in (False, True, "smooth")]
                outs += [m.forward_dynamics(th, dth, tau, friction=f) for f in (False, True, "smooth")]
                outs += [m.coriolis_matrix(th, dth), m.mass_matrix(th), m.nonlinear_effects(th, dth),
                         np.array(m.energy(th, dth)), m.jacobian(th), m.forward_kinematics(th), m.gravity(th)]
            assert all(np.all(np.isfinite(o)) for o in outs)
            worst = max(worst, max(float(np.abs(o).max()) for o in outs))
    finally:
        m.limits = "raise"
    assert worst < 1e12


# --- command line ------------------------------------------------------------------------------------------------

CLI_CASES = [
    # (id, argv (paths as {tmp}, {p:key}), exit code, stderr regex)
    ("unknown command", ["frob"], 2, r"invalid choice: 'frob'"),
    ("show without html", ["show"], 2, r"the following arguments are required: --html"),
    ("show theta words", ["show", "--html", "{tmp}/a.html", "--theta", "a", "b", "c"], 2, r"invalid float value: 'a'"),
    ("show theta NaN", ["show", "--html", "{tmp}/a.html", "--theta", "nan", "0", "0"], 2, r"theta is not finite"),
    ("show theta degrees", ["show", "--html", "{tmp}/a.html", "--theta", "30", "0", "0"], 2,
     r"theta1 = 30 rad .*degrees given for radians"),
    ("show both", ["show", "--html", "{tmp}/a.html", "--theta", "0", "0", "0", "--trajectory", "workspace"], 2,
     r"not allowed with argument"),
    ("show html directory", ["show", "--html", "{tmp}", "--theta", "0", "0", "0"], 2, r"it is a directory"),
    ("show html no folder", ["show", "--html", "{tmp}/no/a.html"], 2, r"folder .* does not exist"),
    ("show csv missing", ["show", "--html", "{tmp}/a.html", "--trajectory", "{tmp}/none.csv"], 2,
     r"cannot read trajectory CSV"),
    ("show csv directory", ["show", "--html", "{tmp}/a.html", "--trajectory", "{tmp}"], 2, r"it is a directory"),
    ("show csv binary", ["show", "--html", "{tmp}/a.html", "--trajectory", "{p:csv_binary}"], 2, r"binary data"),
    ("show csv latin-1", ["show", "--html", "{tmp}/a.html", "--trajectory", "{p:csv_latin1}"], 2, r"not UTF-8"),
    ("show csv 1e6 s", ["show", "--html", "{tmp}/a.html", "--trajectory", "{p:csv_long}"], 2, r"3e\+07 frames"),
    ("show csv degrees", ["show", "--html", "{tmp}/a.html", "--trajectory", "{p:csv_degrees}"], 2, r"degrees"),
    ("report samples -5", ["report", "--samples", "-5", "--html", "{tmp}/r.html"], 2, r"samples must be a positive integer, got -5"),
    ("report samples word", ["report", "--samples", "many"], 2, r"invalid int value: 'many'"),
    ("report html no folder", ["report", "--samples", "1", "--html", "{tmp}/no/r.html"], 2, r"folder .* does not exist"),
    ("generate no folder", ["generate", "--output", "{tmp}/no/x.urdf"], 2, r"folder .* does not exist"),
    ("generate check stale", ["generate", "--check", "--output", "{p:urdf_neg_mass}"], 1, r"stale: "),
    ("solve-inertia data missing", ["solve-inertia", "--data", "{tmp}/none.toml"], 2, r"device data file .*none.toml: it does not exist"),
    ("solve-inertia data l1 1e300", ["solve-inertia", "--data", "{p:data_l1_huge}"], 2, r"1e\+300 m is beyond"),
]


def _argv(env, argv):
    out = []
    for a in argv:
        a = a.replace("{tmp}", str(env.tmp))
        m = re.fullmatch(r"\{p:(\w+)\}", a)
        out.append(str(env.p[m.group(1)]) if m else a)
    return out


@pytest.mark.parametrize("cid, argv, code, match", CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_cli_bad_input(env, capsys, cid, argv, code, match):
    """In process (fast): the exit code, one line on stderr naming the problem, no traceback, nothing written."""
    from phantom_pin.cli import main

    before = {p.name for p in env.tmp.iterdir()}
    urdf_before = URDF_PATH.stat().st_mtime_ns
    try:
        rc = main(_argv(env, argv))
    except SystemExit as e:  # argparse's own usage errors
        rc = e.code
    err = capsys.readouterr().err
    assert rc == code, err
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("stale: ") and "run `phantom" not in ln]
    if code == 2:
        assert len(lines) == 1, err
    assert "Traceback" not in err and re.search(match, err), err
    assert {p.name for p in env.tmp.iterdir()} == before  # no page, no temporary file
    assert URDF_PATH.stat().st_mtime_ns == urdf_before  # report validates before it regenerates the URDF


def test_cli_exit_codes_in_a_real_process(env):
    """The console entry point itself: exit code 2 and one line, no traceback (python -m phantom_pin.cli)."""
    r = subprocess.run([sys.executable, "-m", "phantom_pin.cli", "show", "--html", str(env.tmp / "x.html"),
                        "--trajectory", str(env.p["csv_binary"])], capture_output=True, text=True,
                       timeout=SUBPROCESS_LIMIT, cwd=ROOT)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr


def test_exit_code_table():
    from phantom_pin.cli import EXIT_CODES, exit_code
    from phantom_pin.errors import CheckFailed

    assert exit_code(CheckFailed("x")) == 1
    for err in (ValueError(), TypeError(), OSError(), JointLimitError(), DeviceDataError(), URDFError(),
                ArgumentTypeError(), FileNotFoundError(), MemoryError()):
        assert exit_code(err) == 2, err
    assert exit_code(RuntimeError()) is None  # a bug: re-raised, with its traceback
    assert [c for _, c in EXIT_CODES] == [1, 2, 2, 2, 2]


# --- crashes and hangs, in subprocesses with time limits ------------------------------------------------------


def _run(code: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code), *args], capture_output=True, text=True,
                          timeout=SUBPROCESS_LIMIT, cwd=ROOT)


def test_thread_count_beyond_the_cores_does_not_crash():
    """num_threads=100000 segfaulted inside Pinocchio's ModelPool; now clamped to the cores with a warning."""
    r = _run("""
        import numpy as np, phantom_pin as pp
        m = pp.load()
        tau = m.inverse_dynamics_batch(np.zeros((8, 3)), np.zeros((8, 3)), np.zeros((8, 3)), num_threads=100000)
        print(tau.shape, bool(np.all(np.isfinite(tau))))
    """)
    assert r.returncode == 0, r.stderr  # a segfault is -11
    assert "(8, 3) True" in r.stdout and "more than the" in r.stderr


def test_urdf_with_a_32_mb_comment_loads(tmp_path, monkeypatch):
    """The pre-check is linear in the file's size: one parser feed of the whole file (expat scans each token
    once), never ET.parse's 64 kB chunks, which rescanned the 32 MB comment (17 s before). Checked
    structurally in process and as a hang guard in a subprocess."""
    big = tmp_path / "big.urdf"
    text = URDF_PATH.read_text(encoding="utf-8")
    big.write_text(text.replace("<robot", "<!-- " + "x" * (32 * 1024 * 1024) + " -->\n<robot", 1), encoding="utf-8")
    import xml.etree.ElementTree as ET

    from phantom_description import urdf_check

    feeds = []

    class Counting(ET.XMLParser):
        def feed(self, data):
            feeds.append(len(data))
            return super().feed(data)

    def no_chunked_parse(*a, **k):
        raise AssertionError("ET.parse (chunked) called on a user URDF")

    monkeypatch.setattr(urdf_check.ET, "XMLParser", Counting)
    monkeypatch.setattr(ET, "parse", no_chunked_parse)
    urdf_check.check_urdf(big)
    assert feeds == [big.stat().st_size]
    monkeypatch.undo()
    r = _run("""
        import sys, phantom_pin as pp
        m = pp.load(sys.argv[1])
        print(m.pin_model.nq)
    """, str(big))
    assert r.returncode == 0 and r.stdout.strip() == "3", r.stderr


def test_long_trajectory_and_dev_zero_end_quickly(env):
    """A 2-row CSV spanning 1e6 s asked for 3e7 frames and never ended; /dev/zero grew until memory ran out.
    Both now end with exit code 2 before any allocation (/dev/zero is refused as a special file)."""
    for source, match in ((str(env.p["csv_long"]), "3e+07 frames"), ("/dev/zero", "it is a character device")):
        if source == "/dev/zero" and not Path(source).exists():
            continue
        r = subprocess.run([sys.executable, "-m", "phantom_pin.cli", "show", "--html", str(env.tmp / "z.html"),
                            "--trajectory", source], capture_output=True, text=True, timeout=SUBPROCESS_LIMIT, cwd=ROOT)
        assert r.returncode == 2 and match in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (env.tmp / "z.html").exists()


def test_urdfdom_complaint_becomes_the_error(tmp_path):
    """What urdfdom prints on stderr is captured: it is part of the URDFError, not terminal noise."""
    from phantom_description.urdf_check import call_quietly

    def noisy():
        os.write(2, b"Error: urdfdom says something is wrong\n")
        raise RuntimeError("failed to build")

    with pytest.raises(URDFError, match=r"what: failed to build; the library said: Error: urdfdom says"):
        call_quietly("what", noisy)

    def noisy_ok():
        os.write(2, b"Warning: a minor complaint\n")
        return 7

    from phantom_description.errors import URDFWarning

    with pytest.warns(URDFWarning, match="a minor complaint"):
        assert call_quietly("what", noisy_ok) == 7


# --- files --------------------------------------------------------------------------------------------------------


def test_atomic_write_keeps_the_mode(tmp_path):
    from phantom_description.files import atomic_write_text

    page = tmp_path / "page.html"
    page.write_text("old")
    os.chmod(page, 0o600)
    atomic_write_text(page, "new")
    assert page.read_text() == "new" and stat.S_IMODE(page.stat().st_mode) == 0o600


def test_writer_killed_mid_write_leaves_a_temp_that_the_next_write_removes(tmp_path):
    """SIGKILL between writing the temp file and the rename: the target is intact, the temp stays; the next
    write of the same target removes it (its writer's process is gone)."""
    target = tmp_path / "page.html"
    target.write_text("old")
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent("""
        import os, sys, time
        from phantom_description import files
        os.fsync = lambda fd: time.sleep(600)   # hold the write between temp file and rename
        files.atomic_write_text(sys.argv[1], "half")
    """), str(target)], cwd=ROOT)
    try:
        deadline = time.monotonic() + SUBPROCESS_LIMIT
        while not [p for p in tmp_path.iterdir() if p.name != "page.html"]:
            assert time.monotonic() < deadline and proc.poll() is None, "writer did not start"
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=SUBPROCESS_LIMIT)
    temps = [p.name for p in tmp_path.iterdir() if p.name != "page.html"]
    assert len(temps) == 1 and temps[0].startswith(f".page.html.{proc.pid}.") and target.read_text() == "old"
    from phantom_description.files import atomic_write_text

    atomic_write_text(target, "new")
    assert [p.name for p in tmp_path.iterdir()] == ["page.html"] and target.read_text() == "new"


def test_live_writers_temp_is_not_removed(tmp_path):
    """A temp file of a process that is still running (this one) is left alone."""
    from phantom_description.files import atomic_write_text

    mine = tmp_path / f".page.html.{os.getpid()}.abcdef.tmp"
    mine.write_text("in progress")
    atomic_write_text(tmp_path / "page.html", "new")
    assert mine.exists()


def test_bad_input_count(capsys):
    """The number of bad inputs this module tries (printed for the issue note)."""
    n_api, n_cli = len(API_CASES), len(CLI_CASES)
    n_proc = 4 + 1  # thread count, 32 MB URDF, 1e6 s CSV and /dev/zero, killed writer; + the real-process CLI
    print(f"\n  bad inputs tried: {n_api} API + {n_cli} CLI + {n_proc} in subprocesses = {n_api + n_cli + n_proc}")
    assert n_api + n_cli >= 150
