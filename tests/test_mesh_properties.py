"""Property-based tests of the mesh readers and of `ng.Mesh` arrays (hypothesis).

The property, for every input: either a valid result equal to what a strict reference gives (the
arrays written, or those of the untruncated file), or an `ng.MeshError` whose message names the
file or the argument; never another exception, a crash or a hang.
"""

from __future__ import annotations

import gzip
import struct
import subprocess
import sys
import warnings
from pathlib import Path

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import nodalgraph as ng

SPHERE = ng.icosphere(1)  # 42 vertices, 80 faces: small files, every byte offset affordable
TETRA_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
TETRA_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def off_text(v, f) -> str:
    rows = "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in v.tolist())
    return f"OFF\n{len(v)} {len(f)} 0\n" + rows + "".join(f"3 {a} {b} {c}\n" for a, b, c in f)


def obj_text(v, f) -> str:
    rows = "".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in v.tolist())
    return rows + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f)


def ply_header(fmt, nv, nf) -> str:
    return (
        f"ply\nformat {fmt} 1.0\nelement vertex {nv}\nproperty double x\nproperty double y\n"
        f"property double z\nelement face {nf}\nproperty list uchar int vertex_indices\n"
        "end_header\n"
    )


def ply_ascii(v, f) -> str:
    rows = "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in v.tolist())
    return ply_header("ascii", len(v), len(f)) + rows + "".join(f"3 {a} {b} {c}\n" for a, b, c in f)


def ply_binary(v, f, endian="<") -> bytes:
    fmt = "binary_little_endian" if endian == "<" else "binary_big_endian"
    body = b"".join(struct.pack(f"{endian}3d", *row) for row in v.tolist())
    body += b"".join(struct.pack(f"{endian}B3i", 3, *row) for row in f.tolist())
    return ply_header(fmt, len(v), len(f)).encode() + body


def stl_binary(v, f) -> bytes:
    p = v[f].astype(np.float32)
    body = b"".join(struct.pack("<12fH", 0, 0, 0, *tri.ravel(), 0) for tri in p)
    return b"\0" * 80 + struct.pack("<I", len(f)) + body


WRITERS = {
    "off": off_text,
    "obj": obj_text,
    "ply": ply_ascii,
    "binary.ply": ply_binary,
    "big.ply": lambda v, f: ply_binary(v, f, ">"),
}


def attempt(path: Path, **kwargs):
    """The Mesh read from `path`, or the MeshError; anything else fails the test."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ng.MeshWarning)
            return ng.load_mesh(path, **kwargs)
    except ng.MeshError as exc:
        assert str(path) in str(exc), f"the message does not name the file: {exc}"
        return exc


def write(tmp_path: Path, name: str, data) -> Path:
    path = tmp_path / name
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    return path


# ---------------------------------------------------------------------------------------------
# Round trips: whatever valid mesh is written, the same arrays are read


@st.composite
def valid_meshes(draw):
    """An icosphere(1) moved by a random affine map and noise, with its faces relabelled."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    scale = 10.0 ** draw(st.integers(-30, 30))
    v = SPHERE.vertices @ rng.normal(size=(3, 3)) * scale + rng.normal(size=3) * scale
    v = v + rng.normal(scale=0.01 * scale, size=v.shape)
    order = rng.permutation(SPHERE.n_vertices)
    inverse = np.argsort(order)
    return v[order], inverse[SPHERE.faces][rng.permutation(SPHERE.n_faces)]


@given(mesh=valid_meshes(), fmt=st.sampled_from(sorted(WRITERS)), gz=st.booleans())
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_round_trip_gives_the_written_arrays(tmp_path, mesh, fmt, gz):
    v, f = mesh
    try:
        ng.Mesh(v, f)
    except ng.MeshError:
        assume(False)  # a draw that flipped or squeezed a face: not a valid mesh to write
    data = WRITERS[fmt](v, f)
    data = data.encode() if isinstance(data, str) else data
    name = f"m.{fmt.split('.')[-1]}" + (".gz" if gz else "")
    result = attempt(write(tmp_path, name, gzip.compress(data) if gz else data))
    assert isinstance(result, ng.Mesh), result
    assert np.array_equal(result.vertices, v) and np.array_equal(result.faces, f)


# ---------------------------------------------------------------------------------------------
# Truncation at every byte offset of small valid files


SMALL = {
    "off": off_text(TETRA_V, TETRA_F).encode(),
    "obj": obj_text(TETRA_V, TETRA_F).encode(),
    "ply": ply_ascii(TETRA_V, TETRA_F).encode(),
    "binary.ply": ply_binary(TETRA_V, TETRA_F),
    "big.ply": ply_binary(TETRA_V, TETRA_F, ">"),
    "stl": stl_binary(TETRA_V, TETRA_F),
    "ascii.stl": (
        "solid tetra\n"
        + "".join(
            "facet normal 0 0 0\nouter loop\n"
            + "".join(f"vertex {x!r} {y!r} {z!r}\n" for x, y, z in TETRA_V[face].tolist())
            + "endloop\nendfacet\n"
            for face in TETRA_F
        )
        + "endsolid tetra\n"
    ).encode(),
}


@pytest.mark.parametrize("fmt", sorted(SMALL))
def test_truncation_at_every_byte(tmp_path, fmt):
    data = SMALL[fmt]
    suffix = fmt.split(".")[-1]
    full = attempt(write(tmp_path, f"full.{suffix}", data), repair=True)
    assert isinstance(full, ng.Mesh)
    for end in range(len(data)):
        result = attempt(write(tmp_path, f"cut{end}.{suffix}", data[:end]), repair=True)
        if isinstance(result, ng.MeshError):
            continue
        if data[end:].strip() == b"" or (
            fmt == "ascii.stl" and end >= data.rindex(b"endsolid") + len(b"endsolid")
        ):
            # Only trailing whitespace (or the name after 'endsolid') went: the same mesh.
            assert np.array_equal(result.vertices, full.vertices), end
            assert np.array_equal(result.faces, full.faces), end
        else:
            # Only OBJ has no header to disagree with: a cut between lines is a smaller file of
            # whole records, read as such (every vertex kept, in order).
            assert suffix == "obj", (fmt, end)
            assert data[:end].endswith(b"\n") or data[end:].startswith(b"\n"), end
            kept = data[:end].count(b"\nv ") + data[:end].startswith(b"v ")
            assert np.array_equal(result.vertices, TETRA_V[: result.n_vertices])
            assert result.n_vertices <= kept


# ---------------------------------------------------------------------------------------------
# Header counts off by one, either way, in every format with a header


@pytest.mark.parametrize("fmt", ["off", "ply", "binary.ply", "big.ply"])
@pytest.mark.parametrize(("dv", "df"), [(1, 0), (-1, 0), (0, 1), (0, -1)])
def test_header_counts_off_by_one(tmp_path, fmt, dv, df):
    data = SMALL[fmt]
    nv, nf = len(TETRA_V), len(TETRA_F)
    if fmt == "off":
        bad = data.replace(f"\n{nv} {nf} 0\n".encode(), f"\n{nv + dv} {nf + df} 0\n".encode(), 1)
        promise = rf"promises {nv + dv} vertices and {nf + df} faces"
    else:
        bad = data.replace(
            f"element vertex {nv}\n".encode(), f"element vertex {nv + dv}\n".encode()
        )
        bad = bad.replace(f"element face {nf}\n".encode(), f"element face {nf + df}\n".encode())
        promise = rf"declares .*{nv + dv} vertex, {nf + df} face"
    assert bad != data
    path = write(tmp_path, f"bad.{fmt.split('.')[-1]}", bad)
    with pytest.raises(ng.MeshError, match=rf"{path.name}: .*{promise}"):
        ng.load_mesh(path)


# ---------------------------------------------------------------------------------------------
# Random bytes, and mutations of tokens and lines


@given(data=st.binary(max_size=600), suffix=st.sampled_from(["off", "obj", "ply", "stl"]))
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_random_bytes(tmp_path, data, suffix):
    attempt(write(tmp_path, f"random.{suffix}", data))


@given(
    data=st.binary(max_size=400),
    header=st.sampled_from([b"OFF\n", b"ply\nformat ascii 1.0\n", b"v 0 0 0\n", b"solid x\n"]),
    suffix=st.sampled_from(["off", "obj", "ply", "stl"]),
)
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_random_bytes_after_a_plausible_start(tmp_path, data, header, suffix):
    attempt(write(tmp_path, f"random.{suffix}", header + data))


TOKENS = st.sampled_from(
    ["0", "-1", "3", "4", "1e308", "-1e308", "nan", "inf", "1.5", "x", "", "99999999999999999999",
     "2147483648", "0x10", "1/2/3", "#", "OFF", "f", "v", "end_header", "\t", "3 0 1"]
)  # fmt: skip


@st.composite
def mutations(draw, fmt):
    lines = SMALL[fmt].decode().split("\n")
    kind = draw(st.sampled_from(["delete", "duplicate", "token", "insert", "swap"]))
    i = draw(st.integers(0, len(lines) - 1))
    if kind == "delete":
        del lines[i]
    elif kind == "duplicate":
        lines.insert(i, lines[i])
    elif kind == "insert":
        lines.insert(i, " ".join(draw(st.lists(TOKENS, max_size=5))))
    elif kind == "swap":
        j = draw(st.integers(0, len(lines) - 1))
        lines[i], lines[j] = lines[j], lines[i]
    else:
        words = lines[i].split(" ")
        words[draw(st.integers(0, max(len(words) - 1, 0)))] = draw(TOKENS)
        lines[i] = " ".join(words)
    return kind, i, "\n".join(lines)


@pytest.mark.parametrize("fmt", ["off", "obj", "ply"])
@given(data=st.data())
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_mutated_files(tmp_path, fmt, data):
    kind, line, text = data.draw(mutations(fmt))
    result = attempt(write(tmp_path, f"mutated.{fmt}", text))
    original = SMALL[fmt].decode().split("\n")
    record = original[line].strip() if line < len(original) else ""
    is_record = record and not record.startswith(("OFF", "ply", "format", "element", "property"))
    if fmt != "obj" and kind in ("delete", "duplicate") and is_record and "end_header" != record:
        # One record more or fewer than the header promises: never a mesh.
        assert isinstance(result, ng.MeshError), (kind, line, record)
    if isinstance(result, ng.Mesh) and kind == "token":
        assert result.n_vertices == len(TETRA_V)


# ---------------------------------------------------------------------------------------------
# Inputs that could hang: in a subprocess, with a timeout


HANGING = {
    "huge.off": "OFF\n1000000000000 1000000000000 0\n0 0 0\n",
    "huge.ply": ply_header("binary_little_endian", 10**12, 10**12),
    "hugeascii.ply": ply_header("ascii", 10**12, 10**12) + "0 0 0\n",
    "hugelist.ply": ply_header("binary_little_endian", 3, 1).replace("uchar int", "uint int")
    + "\0" * 72
    + "\xff\xff\xff\xff",
}


def test_huge_promises_fail_quickly_in_a_subprocess(tmp_path):
    for name, text in HANGING.items():
        write(tmp_path, name, text.encode("latin-1"))
    script = (
        "import sys, nodalgraph as ng\n"
        "for path in sys.argv[1:]:\n"
        "    try:\n"
        "        ng.load_mesh(path)\n"
        "    except ng.MeshError as exc:\n"
        "        assert path in str(exc), exc\n"
        "    else:\n"
        "        raise SystemExit(f'{path} loaded')\n"
    )
    paths = [str(tmp_path / name) for name in HANGING]
    done = subprocess.run(
        [sys.executable, "-c", script, *paths], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr


# ---------------------------------------------------------------------------------------------
# ng.Mesh arrays: shapes, dtypes, values

DTYPES = st.sampled_from(
    [np.float64, np.float32, np.float16, np.int64, np.int32, np.uint8, np.int8, np.uint64, bool,
     np.complex128, object, "U3", "S2", "datetime64[s]"]
)  # fmt: skip


@st.composite
def arrays(draw, columns=3):
    dtype = draw(DTYPES)
    shape = draw(
        st.one_of(
            st.tuples(st.integers(0, 6), st.just(columns)),
            hnp.array_shapes(min_dims=0, max_dims=3, max_side=4),
        )
    )
    if np.dtype(dtype).kind in "OUSM":
        return np.zeros(shape, dtype=dtype)
    elements = None
    if np.dtype(dtype).kind == "f":
        elements = st.floats(
            allow_nan=True, allow_infinity=True, width=np.dtype(dtype).itemsize * 8
        )
    return draw(hnp.arrays(dtype, shape, elements=elements))


@given(vertices=arrays(), faces=arrays())
def test_mesh_arrays_are_a_mesh_or_a_named_error(vertices, faces):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ng.MeshWarning)
            mesh = ng.Mesh(vertices, faces, name="drawn")
    except ng.MeshError as exc:
        assert str(exc).startswith("drawn: "), exc
        return
    assert np.array_equal(mesh.vertices, vertices.astype(np.float64))
    assert np.array_equal(mesh.faces, faces.astype(np.int64))
    assert not mesh.vertices.flags.writeable and not mesh.faces.flags.writeable


@given(
    faces=hnp.arrays(
        np.int64, st.tuples(st.integers(1, 12), st.just(3)), elements=st.integers(-2, 6)
    ),
    noise=st.integers(0, 2**32 - 1),
)
def test_random_faces_on_valid_vertices(faces, noise):
    vertices = np.random.default_rng(noise).normal(size=(6, 3))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ng.MeshWarning)
            mesh = ng.Mesh(vertices, faces, name="drawn")
    except ng.MeshError as exc:
        assert str(exc).startswith("drawn: "), exc
        return
    # A valid mesh: manifold, so every ring walks and every edge has one or two faces.
    assert mesh.vertex_neighbors.sizes.sum() == 2 * mesh.n_edges
    assert set(np.unique(mesh.edge_face_counts)) <= {1, 2}
    deficit = 2 * mesh.n_components - mesh.euler_characteristic - len(mesh.boundary_loops)
    assert mesh.genus == (deficit // 2 if mesh.is_orientable else deficit)
