"""OpenHaptics' HD API through ctypes: the types, constants and prototypes the OpenHaptics backend calls.

Every value is from OpenHaptics' own headers (``hdDefines.h``, ``hdDevice.h``, ``hdScheduler.h``, ``hdExport.h``
of OpenHaptics 3.0 for Linux, HD_VERSION 3.00.66; the codes are the same in 3.30.0), not from pyOpenHaptics,
whose ``hd_define.py`` has ``HD_INVALID_OPERATION = 0x0103`` (the header: 0x0102; 0x0103 is
HD_INVALID_INPUT_TYPE), a float default priority (32767.5) and no prototype for ``hdScheduleAsynchronous``, so
that its 64-bit handle is cut to a C int. The points that matter for ctypes (docs/hardware.md):

- ``HDlong``, ``HDulong`` and ``HDSchedulerHandle`` are C ``long``: 8 bytes on Linux x86-64, 4 on Windows
  (``c_long`` / ``c_ulong``, never a fixed 32-bit type);
- ``HDboolean`` is an unsigned char; ``HHD``, ``HDerror``, ``HDenum`` and ``HDCallbackCode`` unsigned ints;
- ``hdGetError`` returns the 12-byte struct ``HDErrorInfo`` by value (``restype`` = the Structure);
- callbacks are ``HDCallbackCode (HDCALLBACK *)(void *)``; ``HDCALLBACK`` is empty on Linux and macOS and
  ``__stdcall`` on Windows, which only a 32-bit Windows build distinguishes (``WINFUNCTYPE``).

:func:`load_library` loads any libHD (a path, or the system's ``libHD.so`` / ``HD.dll``) and declares every
prototype below on it, so a missing symbol is an error at load time, not in the servo loop.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
from pathlib import Path

from ..errors import DeviceError

__all__ = ["HDErrorInfo", "CALLBACK", "load_library", "error_name", "PROTOTYPES"]

# -- types (hdDefines.h, hdScheduler.h) -------------------------------------------------------------------------
HHD = ctypes.c_uint
HDerror = ctypes.c_uint
HDenum = ctypes.c_uint
HDboolean = ctypes.c_ubyte
HDint = ctypes.c_int
HDlong = ctypes.c_long
HDulong = ctypes.c_ulong
HDushort = ctypes.c_ushort
HDdouble = ctypes.c_double
HDCallbackCode = ctypes.c_uint
HDSchedulerHandle = ctypes.c_ulong
HDWaitCode = ctypes.c_uint


class HDErrorInfo(ctypes.Structure):
    """``{HDerror errorCode; int internalErrorCode; HHD hHD}``, returned by value from ``hdGetError``."""

    _fields_ = [("errorCode", HDerror), ("internalErrorCode", ctypes.c_int), ("hHD", HHD)]


_WIN32_STDCALL = sys.platform == "win32" and ctypes.sizeof(ctypes.c_void_p) == 4
#: The scheduler callback type, ``HDCallbackCode (HDCALLBACK *)(void *pUserData)``.
CALLBACK = (ctypes.WINFUNCTYPE if _WIN32_STDCALL else ctypes.CFUNCTYPE)(HDCallbackCode, ctypes.c_void_p)

# -- constants (hdDefines.h, hdScheduler.h) ---------------------------------------------------------------------
HD_DEFAULT_DEVICE = None  # NULL: the first device found
HD_INVALID_HANDLE = 0xFFFFFFFF
HD_TRUE, HD_FALSE = 1, 0
HD_CALLBACK_DONE, HD_CALLBACK_CONTINUE = 0, 1
HD_WAIT_CHECK_STATUS, HD_WAIT_INFINITE = 0, 1
HD_MAX_SCHEDULER_PRIORITY, HD_MIN_SCHEDULER_PRIORITY = 65535, 0
HD_DEFAULT_SCHEDULER_PRIORITY = (HD_MAX_SCHEDULER_PRIORITY + HD_MIN_SCHEDULER_PRIORITY) // 2  # 32767

#: Error codes of ``HDErrorInfo.errorCode`` (hdDefines.h).
ERROR_NAMES = {
    0x0000: "HD_SUCCESS",
    0x0100: "HD_INVALID_ENUM", 0x0101: "HD_INVALID_VALUE", 0x0102: "HD_INVALID_OPERATION",
    0x0103: "HD_INVALID_INPUT_TYPE", 0x0104: "HD_BAD_HANDLE",
    0x0200: "HD_WARM_MOTORS", 0x0201: "HD_EXCEEDED_MAX_FORCE", 0x0202: "HD_EXCEEDED_MAX_FORCE_IMPULSE",
    0x0203: "HD_EXCEEDED_MAX_VELOCITY", 0x0204: "HD_FORCE_ERROR",
    0x0300: "HD_DEVICE_FAULT", 0x0301: "HD_DEVICE_ALREADY_INITIATED", 0x0302: "HD_COMM_ERROR",
    0x0303: "HD_COMM_CONFIG_ERROR", 0x0304: "HD_TIMER_ERROR",
    0x0400: "HD_ILLEGAL_BEGIN", 0x0401: "HD_ILLEGAL_END", 0x0402: "HD_FRAME_ERROR",
    0x0500: "HD_INVALID_PRIORITY", 0x0501: "HD_SCHEDULER_FULL",
    0x0600: "HD_INVALID_LICENSE",
}
HD_SUCCESS = 0x0000

# get / set parameters
HD_CURRENT_POSITION = 0x2050
HD_CURRENT_TRANSFORM = 0x2052
HD_CURRENT_JOINT_ANGLES = 0x2100
HD_CURRENT_GIMBAL_ANGLES = 0x2150
HD_DEVICE_MODEL_TYPE = 0x2501
HD_DEVICE_DRIVER_VERSION = 0x2502
HD_DEVICE_VENDOR = 0x2503
HD_DEVICE_SERIAL_NUMBER = 0x2504
HD_INPUT_DOF = 0x2553
HD_OUTPUT_DOF = 0x2554
HD_CALIBRATION_STYLE = 0x2555
HD_UPDATE_RATE = 0x2600
HD_NOMINAL_MAX_FORCE = 0x2603
HD_NOMINAL_MAX_CONTINUOUS_FORCE = 0x2604
HD_CURRENT_FORCE = 0x2700
HD_CURRENT_JOINT_TORQUE = 0x2703
HD_CURRENT_GIMBAL_TORQUE = 0x2704
HD_LAST_JOINT_TORQUE = 0x2802
# capabilities (hdEnable / hdDisable / hdIsEnabled)
HD_FORCE_OUTPUT = 0x4000
HD_MAX_FORCE_CLAMPING = 0x4001
HD_FORCE_RAMPING = 0x4002
HD_SOFTWARE_FORCE_LIMIT = 0x4003
HD_ONE_FRAME_LIMIT = 0x4004
# calibration
HD_CALIBRATION_OK = 0x5000
HD_CALIBRATION_NEEDS_UPDATE = 0x5001
HD_CALIBRATION_NEEDS_MANUAL_INPUT = 0x5002
HD_CALIBRATION_ENCODER_RESET = 1
HD_CALIBRATION_AUTO = 2
HD_CALIBRATION_INKWELL = 4

_P = ctypes.POINTER
#: name -> (restype, argtypes) of every HD function the backend calls (hdDevice.h, hdScheduler.h).
PROTOTYPES: dict[str, tuple] = {
    "hdInitDevice": (HHD, [ctypes.c_char_p]),
    "hdDisableDevice": (None, [HHD]),
    "hdMakeCurrentDevice": (None, [HHD]),
    "hdGetCurrentDevice": (HHD, []),
    "hdBeginFrame": (None, [HHD]),
    "hdEndFrame": (None, [HHD]),
    "hdGetError": (HDErrorInfo, []),
    "hdGetErrorString": (ctypes.c_char_p, [HDerror]),
    "hdEnable": (None, [HDenum]),
    "hdDisable": (None, [HDenum]),
    "hdIsEnabled": (HDboolean, [HDenum]),
    "hdGetIntegerv": (None, [HDenum, _P(HDint)]),
    "hdGetDoublev": (None, [HDenum, _P(HDdouble)]),
    "hdGetLongv": (None, [HDenum, _P(HDlong)]),
    "hdGetString": (ctypes.c_char_p, [HDenum]),
    "hdSetDoublev": (None, [HDenum, _P(HDdouble)]),
    "hdCheckCalibration": (HDenum, []),
    "hdUpdateCalibration": (None, [HDenum]),
    "hdStartScheduler": (None, []),
    "hdStopScheduler": (None, []),
    "hdSetSchedulerRate": (None, [HDulong]),
    "hdScheduleAsynchronous": (HDSchedulerHandle, [CALLBACK, ctypes.c_void_p, HDushort]),
    "hdUnschedule": (None, [HDSchedulerHandle]),
    "hdWaitForCompletion": (HDboolean, [HDSchedulerHandle, HDWaitCode]),
    "hdGetSchedulerTimeStamp": (HDdouble, []),
}


def error_name(code: int) -> str:
    """The ``HD_`` name of an error code (``HD_UNKNOWN_ERROR_0x....`` for a code the header does not define)."""
    return ERROR_NAMES.get(int(code), f"HD_UNKNOWN_ERROR_{int(code):#06x}")


def _candidates() -> list[str]:
    if sys.platform == "win32":
        return ["HD.dll"]
    found = ctypes.util.find_library("HD")
    return ([found] if found else []) + ["libHD.so", "libHD.so.3.0", "libHD.so.3.3.0"]


def load_library(library: str | os.PathLike | None = None):
    """The HD library with every prototype of :data:`PROTOTYPES` declared: ``library`` a path to any libHD (a
    vendor's, or the emulation the tests build), or None for the system's (``find_library('HD')``, then
    ``libHD.so``; ``HD.dll`` on Windows). Raises :class:`phantom_pin.errors.DeviceError` (an OSError) naming what
    was tried when none loads, or naming the missing symbol."""
    loader = ctypes.WinDLL if _WIN32_STDCALL else ctypes.CDLL  # type: ignore[attr-defined]
    if library is not None:
        path = Path(os.fspath(library))
        if not path.is_file():
            raise DeviceError(f"library: no such file {str(path)!r} (expected a path to OpenHaptics' libHD)")
        names = [str(path.resolve())]
    else:
        names = _candidates()
    errors = []
    lib = None
    for name in names:
        try:
            lib = loader(name)
            break
        except OSError as e:
            errors.append(f"{name}: {e}")
    if lib is None:
        hint = "" if library is not None else (" (install OpenHaptics and its device driver, or pass library=PATH / "
                                               "--library PATH to a libHD)")
        raise DeviceError("cannot load OpenHaptics' HD library" + hint + ": " + "; ".join(errors))
    for fname, (restype, argtypes) in PROTOTYPES.items():
        try:
            f = getattr(lib, fname)
        except AttributeError:
            raise DeviceError(f"library {names[0]!r} has no symbol {fname} (is it OpenHaptics' libHD?)") from None
        f.restype = restype
        f.argtypes = argtypes
    return lib
