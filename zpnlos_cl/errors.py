"""Errors a user can cause, each with a one-line message that names the problem and the fix.

The command line prints these without a traceback and exits with status 2; anything else that
escapes is a bug.
"""


class ZpnlosError(Exception):
    """Base class of every error a user can cause (bad input, bad option, missing device)."""


class CaptureError(ZpnlosError, ValueError):
    """A capture (in memory or in a file) is malformed or not supported."""


class OptionError(ZpnlosError, ValueError):
    """A reconstruction option (lens, bits, wavelength, planes, storage, ...) is out of range."""


class DeviceError(ZpnlosError, RuntimeError):
    """No usable OpenCL device, or an OpenCL program failed to build on the chosen device."""


class FFTLibraryError(DeviceError):
    """An FFT library computed wrong transforms (or did not run) on the device: recorded for
    the device, so that the default FFT choice takes another library from then on."""


class ZpnlosWarning(UserWarning):
    """A lens and geometry in a region where that lens is known to alias or fail
    (see :mod:`zpnlos_cl.physics.limits`); the reconstruction still runs."""


def first_line(error: BaseException) -> str:
    """The first line of an error's message (its type's name when it has none): how a failure
    is reported in one line."""
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__
