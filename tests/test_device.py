"""Device choice follows --device, then PYOPENCL_CTX, then the first GPU, then PoCL's CPU."""

import pytest

from zpnlos_cl import DeviceError
from zpnlos_cl.backends.opencl import device as devices


def test_default_device_is_found_and_named():
    choice = devices.choose_device()
    assert choice.name and choice.reason


def test_explicit_device_wins_over_the_environment(monkeypatch):
    monkeypatch.setenv("PYOPENCL_CTX", "99:0")
    choice = devices.choose_device("0:0")
    assert (choice.platform_index, choice.device_index) == (0, 0)
    assert "--device" in choice.reason


def test_environment_is_followed_without_an_explicit_device(monkeypatch):
    monkeypatch.setenv("PYOPENCL_CTX", "0")
    assert "PYOPENCL_CTX" in devices.choose_device().reason


def test_device_by_name_part(monkeypatch):
    monkeypatch.delenv("PYOPENCL_CTX", raising=False)
    first = devices.list_devices()[0][2]
    assert devices.choose_device(first.name.split()[0]).device == first


@pytest.mark.parametrize("spec", ["7:3", "no-such-device-name"])
def test_unknown_device_is_a_clear_error(spec):
    with pytest.raises(DeviceError, match="zpnlos devices"):
        devices.choose_device(spec)


def test_no_device_at_all_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(devices, "list_devices", lambda: [])
    with pytest.raises(DeviceError, match="no OpenCL device found"):
        devices.choose_device()


def test_a_kernel_that_fails_to_build_names_the_device_and_first_error(device, monkeypatch):
    monkeypatch.setattr(devices, "kernel_source",
                        lambda name, suffix=".cl": "__kernel void k(__global float *a) { a[0] = b; }")
    with pytest.raises(DeviceError) as error:
        device.program("broken_for_test")
    message = str(error.value)
    assert device.name in message and "broken_for_test.cl" in message
    assert "error" in message.lower() and "\n" not in message


def test_first_build_error_picks_the_first_error_line():
    log = "Build on <device>:\n\n<source>:3:5: error: use of undeclared identifier 'b'\nmore"
    assert devices.first_build_error(log) == "<source>:3:5: error: use of undeclared identifier 'b'"


def test_missing_kernel_source_is_a_clear_error():
    with pytest.raises(DeviceError, match="missing; reinstall"):
        devices.kernel_source("no_such_kernel")
