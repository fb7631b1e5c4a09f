"""The logs users have, read as identification records (times, theta, tau): the identification CSV, an OpenHaptics
log and a DAQ log. The format is told by the header (columns in any order, more columns ignored, a byte-order mark
is fine; the one CSV reader, phantom_pin.csv_table):

| format | columns | converted by |
|---|---|---|
| identification CSV | ``time, theta1, theta2, theta3`` [rad] and ``tau1, tau2, tau3`` [N m] (or ``current1..3`` [A]) | phantom_pin.identification.files |
| OpenHaptics log | ``time`` [s], ``hd_joint_angle1..3`` [rad] (``HD_CURRENT_JOINT_ANGLES``, the third absolute), ``hd_joint_torque1..3`` [mN m] (the joint torques commanded in the servo loop, ``HD_CURRENT_JOINT_TORQUE``; ``HD_LAST_JOINT_TORQUE`` reads them back) | phantom_pin.device.HDConvention: theta_i = s_i j_i + o_i, tau_i = s_i hd_torque_i / 1000 |
| DAQ log | ``time`` [s], ``counts1..3`` (encoder counts, x4 decoding, integers) and ``current1..3`` [A] (the motor currents commanded) | phantom_pin.device.Device: theta_i = offset_i + d_i counts_i q_i, tau_i = m_i r_i k_t I_i |

The torques must be those the motors applied (commanded torques or currents: the identification fits the
dynamics of the arm as driven). The convention of an OpenHaptics device (signs and offsets) and the calibration
of a DAQ rig (offsets, encoder and motor directions) are the user's: defaults are the identity and zero.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from phantom_description.device_data import DeviceData

from ..csv_table import read_csv_table
from ..device import Device, HDConvention
from ..errors import IdentificationDataError

__all__ = ["FORMATS", "HD_COLUMNS", "DAQ_COLUMNS", "load_record", "load_openhaptics_log", "load_daq_log"]

FORMATS = ("identification", "openhaptics", "daq")
HD_COLUMNS = ("time", "hd_joint_angle1", "hd_joint_angle2", "hd_joint_angle3", "hd_joint_torque1", "hd_joint_torque2",
              "hd_joint_torque3")
DAQ_COLUMNS = ("time", "counts1", "counts2", "counts3", "current1", "current2", "current3")


def _table(path, groups, what: str):
    from .files import MAX_CSV_BYTES

    return read_csv_table(path, ("time",), alternatives=groups, what=what, max_bytes=MAX_CSV_BYTES,
                          error=IdentificationDataError, min_rows=3,
                          limit_name="phantom_pin.identification.files.MAX_CSV_BYTES, about 40 minutes at 1 kHz; split "
                                     "the record or decimate it")


def _times(table) -> np.ndarray:
    t = table.values[:, 0]
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0]) + 1
        raise IdentificationDataError(f"{table.path}, line {table.lines[i]}: time is not strictly increasing (data "
                                      f"row {i + 1}): {t[i]!r} s after {t[i - 1]!r} s")
    return t


def _from_hd(table, convention: HDConvention | None):
    c = convention if convention is not None else HDConvention()
    if not isinstance(c, HDConvention):
        raise TypeError(f"convention must be a phantom_pin.device.HDConvention, got {type(convention).__name__}")
    try:
        return _times(table), c.theta(table.values[:, 1:4]), c.torque(table.values[:, 4:7])
    except ValueError as e:
        raise IdentificationDataError(f"{table.path}: {e}") from None


def _from_daq(table, device: Device | None):
    d = device if device is not None else Device()
    if not isinstance(d, Device):
        raise TypeError(f"device must be a phantom_pin.device.Device, got {type(device).__name__}")
    counts = table.values[:, 1:4]
    bad = np.flatnonzero(np.any(counts != np.round(counts), axis=1))
    if bad.size:
        i = int(bad[0])
        raise IdentificationDataError(f"{table.path}, line {table.lines[i]}: counts must be integers (encoder counts), "
                                      f"got {counts[i].tolist()}")
    try:
        return _times(table), d.counts_to_theta(counts), d.current_to_torque(table.values[:, 4:7])
    except ValueError as e:
        raise IdentificationDataError(f"{table.path}: {e}") from None


def load_openhaptics_log(path: str | os.PathLike, convention: HDConvention | None = None
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times [s], theta (n, 3) [rad], tau (n, 3) [N m]) of an OpenHaptics log (module docstring), through
    ``convention`` (phantom_pin.device.HDConvention; default the identity)."""
    return _from_hd(_table(path, (HD_COLUMNS[1:],), "OpenHaptics log"), convention)


def load_daq_log(path: str | os.PathLike, device: Device | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times [s], theta (n, 3) [rad], tau (n, 3) [N m]) of a DAQ log of encoder counts and motor currents
    (module docstring), through ``device`` (phantom_pin.device.Device: the rig's offsets and directions)."""
    return _from_daq(_table(path, (DAQ_COLUMNS[1:],), "DAQ log"), device)


def load_record(path: str | os.PathLike, *, convention: HDConvention | None = None, device: Device | None = None,
                data: DeviceData | None = None) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], str]:
    """One record and its format ("identification", "openhaptics" or "daq"), told by the header (module
    docstring); ``convention`` for an OpenHaptics log, ``device`` for a DAQ log, ``data`` (the drives) for an
    identification CSV with currents. Errors name the file, the line and the problem."""
    from .files import CSV_COLUMNS, CURRENT_COLUMNS

    groups = (CSV_COLUMNS[1:], CSV_COLUMNS[1:4] + CURRENT_COLUMNS, HD_COLUMNS[1:], DAQ_COLUMNS[1:])
    table = _table(Path(path), groups, "measurement CSV (identification CSV, OpenHaptics or DAQ log)")
    cols = table.columns[1:]
    if cols == HD_COLUMNS[1:]:
        return _from_hd(table, convention), "openhaptics"
    if cols == DAQ_COLUMNS[1:]:
        return _from_daq(table, device), "daq"
    t = _times(table)
    tau = table.values[:, 4:7]
    if cols[3:] == CURRENT_COLUMNS:
        from phantom_description.actuation import load_actuation

        tau = load_actuation(data).torque_from_currents(tau)
    return (t, table.values[:, 1:4], tau), "identification"
