"""Specification of the programs kept as binaries on disk (:mod:`.opencl.binaries`).

A program is built from its source the first two times for a device, build options and source
(the first leaves a marker, the second keeps the binary: a program built once never pays for
fetching its binary); later builds load the kept binary instead, and run the same. A binary that
cannot be loaded is built again from its source and replaced; a folder that cannot be written
only loses the cache. reikna's computations build through the same cache. A source that does not
compile is still refused with the compiler's error.
"""

import numpy as np
import pyopencl as cl
import pyopencl.array as cla
import pytest

from zpnlos_cl.backends.opencl import binaries

SOURCE = "__kernel void twice(__global float *x) { int i = get_global_id(0); x[i] *= 2.0f; }"
OPTIONS = "-cl-std=CL1.2"


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(tmp_path))
    return tmp_path / binaries.FOLDER


@pytest.fixture
def source_builds(monkeypatch):
    """The sources built from now on (a program made from a binary is not counted)."""
    built = []
    original = cl.Program

    def program(context, *args):
        if len(args) == 1:  # from a source
            built.append(args[0])
        return original(context, *args)

    monkeypatch.setattr(cl, "Program", program)
    return built


def runs_twice(device, program) -> bool:
    x = cla.to_device(device.queue, np.arange(8, dtype=np.float32))
    program.twice(device.queue, (8,), None, x.data)
    return bool(np.array_equal(x.get(), 2 * np.arange(8, dtype=np.float32)))


def build_twice(device, source=SOURCE):
    """Two builds of ``source``: a marker, then its binary kept."""
    for _ in range(2):
        binaries.build(device.context, device.device, source, OPTIONS)


def test_a_program_built_twice_from_source_is_then_built_from_its_binary(device, folder,
                                                                         source_builds):
    first = binaries.build(device.context, device.device, SOURCE, OPTIONS)
    assert source_builds == [SOURCE] and not list(folder.glob("*.bin"))  # a marker only
    assert len(list(folder.glob("*.seen"))) == 1
    second = binaries.build(device.context, device.device, SOURCE, OPTIONS)
    assert source_builds == [SOURCE, SOURCE] and len(list(folder.glob("*.bin"))) == 1
    third = binaries.build(device.context, device.device, SOURCE, [OPTIONS])
    assert source_builds == [SOURCE, SOURCE]  # the kept binary, no third source build
    assert all(runs_twice(device, p) for p in (first, second, third))


def test_the_binary_is_named_by_the_device_the_options_and_the_source(device):
    path = binaries.binary_path(device.device, SOURCE, OPTIONS)
    assert binaries.binary_path(device.device, SOURCE, OPTIONS) == path
    assert binaries.binary_path(device.device, SOURCE + "\n", OPTIONS) != path
    assert binaries.binary_path(device.device, SOURCE, OPTIONS + " -cl-mad-enable") != path


def test_a_binary_that_does_not_load_is_built_again_and_replaced(device, folder,
                                                                 source_builds):
    build_twice(device)
    (path,) = folder.glob("*.bin")
    good = path.read_bytes()
    path.write_bytes(b"not a program binary")
    program = binaries.build(device.context, device.device, SOURCE, OPTIONS)
    assert source_builds == [SOURCE] * 3 and runs_twice(device, program)
    assert path.read_bytes() != b"not a program binary" and len(path.read_bytes()) == len(good)


def test_a_folder_that_cannot_be_written_only_loses_the_cache(device, tmp_path, monkeypatch):
    blocked = tmp_path / "a file"
    blocked.write_text("")
    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(blocked))
    for _ in range(3):
        assert runs_twice(device, binaries.build(device.context, device.device, SOURCE,
                                                 OPTIONS))


def test_a_source_that_does_not_compile_is_refused_with_the_compilers_error(device, folder):
    for _ in range(2):
        with pytest.raises(cl.Error, match="undeclared identifier"):
            binaries.build(device.context, device.device,
                           SOURCE.replace("x[i] *=", "y[i] *="), OPTIONS)
    assert not list(folder.glob("*"))


def test_reikna_computations_build_through_the_cache(device, folder, source_builds):
    from reikna.algorithms import PureParallel
    from reikna.core import Parameter, Annotation, Type

    def doubled(thread):
        t = Type(np.float32, shape=(16,))
        computation = PureParallel(
            [Parameter("output", Annotation(t, "o")), Parameter("input", Annotation(t, "i"))],
            "${output.store_idx}(${idxs[0]}, ${input.load_idx}(${idxs[0]}) * 2.0f);")
        compiled = computation.compile(thread)
        x = thread.to_device(np.arange(16, dtype=np.float32))
        y = thread.empty_like(x)
        compiled(y, x)
        return y.get()

    first = doubled(binaries.reikna_thread(device.queue))
    doubled(binaries.reikna_thread(device.queue))
    built = len(source_builds)
    assert built >= 2 and list(folder.glob("*.bin"))
    third = doubled(binaries.reikna_thread(device.queue))
    assert len(source_builds) == built  # every program of the third thread from its binary
    assert np.array_equal(first, 2 * np.arange(16)) and np.array_equal(third, first)
