"""The MATLAB v5 reader of numeric arrays gives what scipy.io.loadmat gives — for files scipy
writes, for files written MATLAB's way (narrower storage types, small elements, big-endian) and
for the releases' own files — and leaves every other file to scipy.io."""

import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from measured_files import DATA

from zpnlos_cl.io.formats import mat5, matlab

NUMERIC = {
    "double": np.arange(12.0).reshape(3, 4) - 5.5,
    "single": np.linspace(-1, 1, 24, dtype=np.float32).reshape(2, 3, 4),
    "int8": np.array([[-128, 0, 127]], np.int8),
    "uint16": np.arange(60, dtype=np.uint16).reshape(3, 4, 5) * 1000,
    "int32": np.array([[-(2**31), 2**31 - 1]], np.int32),
    "uint64": np.array([[2**64 - 1, 0, 7]], np.uint64),
    "int64": np.array([[-(2**62), 5]], np.int64),
    "complex64": (np.arange(6) + 1j * np.arange(6)[::-1]).astype(np.complex64).reshape(2, 3),
    "complex128": np.array([[1 + 2j, -3.5j]]),
    "logical": np.array([[True, False, True]]),
    "scalar": 2.5,
    "vector": np.arange(5.0),  # written as 1 x 5
    "empty": np.zeros((0, 3)),
    "fortran": np.asfortranarray(np.arange(24.0).reshape(4, 6)),
}


def same_as_scipy(path: Path):
    ours = mat5.read_numeric(path)
    assert ours is not None, "read by scipy.io instead"
    theirs = {k: v for k, v in scipy.io.loadmat(path).items() if not k.startswith("__")}
    assert list(ours) == list(theirs)
    for name, value in theirs.items():
        got = ours[name]
        assert got.shape == value.shape, name
        assert got.dtype == value.dtype.newbyteorder("="), name
        np.testing.assert_array_equal(got, value, err_msg=name)
        assert got.flags.f_contiguous, name  # MATLAB's column-major order
    return ours


@pytest.mark.parametrize("compressed", [False, True], ids=["plain", "compressed"])
def test_every_numeric_array_scipy_writes_is_read_as_scipy_reads_it(tmp_path, compressed):
    path = tmp_path / "numeric.mat"
    scipy.io.savemat(path, NUMERIC, do_compression=compressed)
    ours = same_as_scipy(path)
    assert ours["logical"].dtype == np.uint8  # a logical array as stored, as loadmat gives it
    assert not ours["double"].flags.writeable  # a view of the file's bytes


def element(kind: int, payload: bytes, order: str = "<", small: bool = False) -> bytes:
    """One data element: its tag (small: type and count as two uint16 in 4 bytes) and its
    data, padded to 8 bytes."""
    if small:
        assert len(payload) <= 4
        return struct.pack(order + "I", len(payload) << 16 | kind) + payload.ljust(4, b"\0")
    return struct.pack(order + "II", kind, len(payload)) + payload + b"\0" * (-len(payload) % 8)


def matlab_style_file(path: Path, order: str = "<", compress: bool = True) -> np.ndarray:
    """A file as MATLAB writes a 3 x 4 x 5 double array of whole numbers named ``rect``: its
    values stored as uint16 (as in the light-cone-transform release's files), its name in a
    small element; and a complex single 2 x 1 ``z`` stored as int8 parts. Returns rect's values."""
    rect = np.arange(60).reshape(3, 4, 5) * 1000
    header = b"MATLAB 5.0 MAT-file, written MATLAB's way".ljust(116) + b"\0" * 8
    header += struct.pack(order + "H", 0x0100) + (b"IM" if order == "<" else b"MI")

    def matrix(mclass, flags, dims, name, *parts):
        body = element(6, struct.pack(order + "II", mclass | flags, 0), order)
        body += element(5, struct.pack(order + f"{len(dims)}i", *dims), order)
        body += element(1, name, order, small=len(name) <= 4)
        for kind, values in parts:
            body += element(kind, values, order)
        whole = struct.pack(order + "II", 14, len(body)) + body
        return struct.pack(order + "II", 15, len(zlib.compress(whole))) + zlib.compress(
            whole) if compress else whole

    u16 = (rect.reshape(-1, order="F").astype(np.uint16)).astype(order + "u2").tobytes()
    z = matrix(7, 1 << 11, (2, 1), b"z", (1, np.array([3, -4], np.int8).tobytes()),
               (1, np.array([-1, 2], np.int8).tobytes()))
    path.write_bytes(header + matrix(6, 0, rect.shape, b"rect", (4, u16)) + z)
    return rect


@pytest.mark.parametrize("order", ["<", ">"], ids=["little-endian", "big-endian"])
@pytest.mark.parametrize("compress", [True, False], ids=["compressed", "plain"])
def test_a_file_written_matlabs_way_is_read_as_scipy_reads_it(tmp_path, order, compress):
    path = tmp_path / "release.mat"
    rect = matlab_style_file(path, order, compress)
    ours = same_as_scipy(path)
    assert ours["rect"].dtype == np.uint16 and np.array_equal(ours["rect"], rect)
    assert ours["z"].dtype == np.complex128  # from 1-byte parts, as loadmat makes it
    assert np.array_equal(ours["z"], [[3 - 1j], [-4 + 2j]])


@pytest.mark.parametrize("value", [
    {"a": 1.0, "b": np.ones((2, 2))},  # a struct
    np.array([[np.ones(2), np.zeros(3)]], dtype=object),  # a cell
    "a text",  # a char array
], ids=["struct", "cell", "char"])
def test_a_file_holding_anything_else_is_left_to_scipy(tmp_path, value):
    path = tmp_path / "other.mat"
    scipy.io.savemat(path, {"numbers": np.ones((2, 2)), "other": value})
    assert mat5.read_numeric(path) is None
    fields, version, _ = matlab.load(path, str(path))  # read by scipy.io, as before
    assert version == "v5" and np.array_equal(fields["numbers"], np.ones((2, 2)))


def test_a_compressed_struct_is_told_before_it_is_inflated(tmp_path, monkeypatch):
    """A file whose first variable is a struct (as Ahn et al.'s NLOSDATA) is handed to scipy.io
    after reading its first bytes, not after inflating all of it."""
    path = tmp_path / "struct.mat"
    scipy.io.savemat(path, {"NLOSDATA": {"transient": np.ones((8, 8, 64))}}, do_compression=True)
    inflated = []
    monkeypatch.setattr(mat5.zlib, "decompress", lambda data: inflated.append(data))
    assert mat5.read_numeric(path) is None and inflated == []


def test_a_compressed_variable_is_inflated_once_into_the_size_its_tag_states(tmp_path,
                                                                            monkeypatch):
    path = tmp_path / "matlab.mat"
    matlab_style_file(path)
    sizes = []
    inflate = zlib.decompress
    monkeypatch.setattr(mat5.zlib, "decompress", lambda data, bufsize: sizes.append(bufsize)
                        or inflate(data, bufsize=bufsize))
    arrays = mat5.read_numeric(path)
    assert [len(inflate(c)) for c in compressed_bodies(path)] == sizes  # one buffer each
    np.testing.assert_array_equal(arrays["rect"], scipy.io.loadmat(path)["rect"])


def test_a_tag_that_overstates_its_size_allocates_no_more_than_deflate_can_inflate(
        tmp_path, monkeypatch):
    flags = element(6, struct.pack("<II", 6, 0))  # a double array's flags, then nothing
    body = struct.pack("<II", 14, 0x7FFFFFF0) + flags + bytes(48)  # claims 2 GiB
    packed = zlib.compress(body)
    header = b"MATLAB 5.0 MAT-file".ljust(116) + b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM"
    path = tmp_path / "lying.mat"
    path.write_bytes(header + struct.pack("<II", 15, len(packed)) + packed)
    sizes = []
    inflate = zlib.decompress
    monkeypatch.setattr(mat5.zlib, "decompress", lambda data, bufsize: sizes.append(bufsize)
                        or inflate(data, bufsize=bufsize))
    assert mat5.read_numeric(path) is None
    assert sizes and max(sizes) <= mat5.MAX_RATIO * len(packed)


def compressed_bodies(path: Path) -> list[bytes]:
    """The zlib streams of a v5 file's compressed top-level elements."""
    data, position, bodies = path.read_bytes(), 128, []
    while position < len(data):
        kind, count = struct.unpack_from("<II", data, position)
        if kind == 15:
            bodies.append(data[position + 8:position + 8 + count])
        position += 8 + count
    return bodies


def test_a_sparse_array_is_left_to_scipy(tmp_path):
    from scipy.sparse import csc_array

    path = tmp_path / "sparse.mat"
    scipy.io.savemat(path, {"s": csc_array(np.eye(3))})
    assert mat5.read_numeric(path) is None


@pytest.mark.parametrize("damage", ["truncated", "bad stream", "no header"])
def test_a_damaged_file_is_left_to_scipy(tmp_path, damage):
    path = tmp_path / "damaged.mat"
    scipy.io.savemat(path, NUMERIC, do_compression=True)
    data = path.read_bytes()
    data = {"truncated": data[:len(data) // 2],
            "bad stream": data[:200] + bytes(len(data) - 200),
            "no header": data[:60]}[damage]
    path.write_bytes(data)
    assert mat5.read_numeric(path) is None


REAL = sorted(DATA.glob("*/*.mat")) if DATA.is_dir() else []


@pytest.mark.skipif(not REAL, reason="the releases' files are not on this machine")
@pytest.mark.parametrize("path", REAL, ids=[f"{p.parent.name}/{p.name}" for p in REAL])
def test_the_releases_numeric_files_are_read_as_scipy_reads_them(path):
    if mat5.read_numeric(path) is None:
        pytest.skip(f"{path.name} holds more than numeric arrays (read by scipy.io)")
    same_as_scipy(path)


READS_WITHOUT_SCIPY_IO = """
import sys
from zpnlos_cl.io.formats import read_capture
capture = read_capture(sys.argv[1])
print(capture.shape, any(m.startswith(("scipy.io", "scipy.sparse")) for m in sys.modules))
"""


def test_reading_a_release_file_of_numeric_arrays_never_imports_scipy_io(tmp_path):
    """The light-cone-transform release's layout (rect_data, width) is read by this reader
    alone: scipy.io, and the scipy.sparse it loads, stay unimported."""
    path = tmp_path / "release.mat"
    scipy.io.savemat(path, {"rect_data": np.ones((8, 8, 64), np.uint16), "width": 0.4})
    done = subprocess.run([sys.executable, "-c", READS_WITHOUT_SCIPY_IO, str(path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-3:] == ["(8,", "8)", "False"]
