"""Mesh files: what real exporters write loads, a file that disagrees with itself does not.

The same defect gets the same answer in OFF, PLY and OBJ; every mesh under ../shared/data loads
to the arrays it loaded to before the readers became strict (tests/data/mesh_baseline.json).
"""

from __future__ import annotations

import gzip
import hashlib
import json
import os
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest

import nodalgraph as ng
from nodalgraph.errors import MeshError, MeshWarning

# A unit square split into two triangles, and the same square as one quad.
SQUARE_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
SQUARE_F = np.array([[0, 1, 2], [0, 2, 3]])


def write(tmp_path: Path, name: str, data) -> Path:
    path = tmp_path / name
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    return path


def load_quietly(path, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        return ng.load_mesh(path, **kwargs)


def load_strictly(path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return ng.load_mesh(path)


def ply_header(fmt: str, n_vertices: int, n_faces: int, vertex_extra="", extra_elements=""):
    return (
        f"ply\nformat {fmt} 1.0\ncomment made by a test\nobj_info nothing\n"
        f"element vertex {n_vertices}\nproperty float x\nproperty float y\nproperty float z\n"
        f"{vertex_extra}element face {n_faces}\nproperty list uchar int vertex_indices\n"
        f"{extra_elements}end_header\n"
    )


# ---------------------------------------------------------------------------------------------
# What exporters write


VALID = {
    "plain.off": "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
    "comments.off": (
        "# exported\nOFF # keyword\n\n# counts\n4 2 5\n0 0 0 # first\n1 0 0\n\n1 1 0\n0 1 0\n"
        "3 0 1 2\n# between\n3 0 2 3\n\n# end\n"
    ),
    "crlf.off": "OFF\r\n4 2 0\r\n0 0 0\r\n1 0 0\r\n1 1 0\r\n0 1 0\r\n3 0 1 2\r\n3 0 2 3\r\n",
    "counts_on_keyword_line.off": "OFF 4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
    "colours.off": (
        "COFF\n4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n0 1 0 9 9 9 255\n"
        "3 0 1 2 0.5 0.5 0.5\n3 0 2 3 1 0 0 1\n"
    ),
    "quad.off": "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
    "plain.obj": "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n",
    "attributes.obj": (
        "# Blender\nmtllib missing.mtl\no square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\ng part\nusemtl none\ns off\n"
        "f 1/1/1 2/2/1 3/3/1\nf 1//1 3//1 4//1\n"
    ),
    "crlf.obj": "v 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\n\r\nf 1 2 3\r\nf 1 3 4\r\n",
    "negative.obj": "v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\nv 0 1 0\nf 1 -2 -1\n",
    "quad.obj": "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
    "ascii.ply": ply_header("ascii", 4, 2) + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
    "extra.ply": (
        ply_header(
            "ascii",
            4,
            2,
            vertex_extra="property float nx\nproperty uchar red\n",
            extra_elements="property uchar flags\nelement edge 1\nproperty int vertex1\n"
            "property int vertex2\n",
        )
        + "0 0 0 0 255\n1 0 0 0 255\n1 1 0 0 255\n0 1 0 0 255\n3 0 1 2 7\n3 0 2 3 7\n0 2\n"
    ),
    "crlf.ply": (
        ply_header("ascii", 4, 2) + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"
    ).replace("\n", "\r\n"),
    "quad.ply": ply_header("ascii", 4, 1) + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
}


def binary_ply(endian: str, vertices=SQUARE_V, faces=SQUARE_F, tail=b"") -> bytes:
    fmt = "binary_little_endian" if endian == "<" else "binary_big_endian"
    body = b"".join(struct.pack(f"{endian}3f", *v) for v in vertices)
    body += b"".join(struct.pack(f"{endian}B3i", 3, *f) for f in faces)
    return ply_header(fmt, len(vertices), len(faces)).encode() + body + tail


def same_triangles(faces, expected) -> bool:
    """Equal as sets of triangles, each up to a rotation of its corners (its winding kept)."""

    def canonical(f):
        f = np.asarray(f)
        first = np.argmin(f, axis=1)[:, None]
        return np.unique(np.take_along_axis(f, (first + np.arange(3)) % 3, axis=1), axis=0)

    return np.array_equal(canonical(faces), canonical(expected))


@pytest.mark.parametrize("name", sorted(VALID))
def test_what_exporters_write_loads(tmp_path, name):
    mesh = load_strictly(write(tmp_path, name, VALID[name]))
    assert np.array_equal(mesh.vertices, SQUARE_V)
    if name.startswith("quad"):
        # The split of a quad: OBJ's is trimesh's (0 1 2, 2 3 0), OFF's and PLY's the fan.
        assert same_triangles(mesh.faces, SQUARE_F)
    else:
        assert np.array_equal(mesh.faces, SQUARE_F)


@pytest.mark.parametrize("endian", ["<", ">"])
def test_binary_ply_of_both_endians(tmp_path, endian):
    mesh = load_strictly(write(tmp_path, "square.ply", binary_ply(endian)))
    assert np.array_equal(mesh.vertices, SQUARE_V) and np.array_equal(mesh.faces, SQUARE_F)


@pytest.mark.parametrize("kind", ["ascii", "binary"])
def test_stl_of_both_kinds(tmp_path, kind):
    import trimesh

    data = trimesh.Trimesh(SQUARE_V, SQUARE_F, process=False).export(
        file_type="stl" if kind == "binary" else "stl_ascii"
    )
    path = write(tmp_path, "square.stl", data)
    with pytest.warns(MeshWarning, match="repeat the position"):
        soup = ng.load_mesh(path)
    assert soup.n_faces == 2 and soup.n_vertices == 6
    with pytest.warns(MeshWarning, match="merged 2 duplicate vertices"):
        mesh = ng.load_mesh(path, repair=True)
    assert np.array_equal(mesh.vertices, SQUARE_V) and mesh.n_faces == 2


def test_gzip_compressed_files(tmp_path):
    mesh = load_strictly(
        write(tmp_path, "square.off.gz", gzip.compress(VALID["plain.off"].encode()))
    )
    assert np.array_equal(mesh.faces, SQUARE_F)


# ---------------------------------------------------------------------------------------------
# A file that disagrees with its own header: the same answer in every format

OFF_HEAD = "OFF\n4 2 0\n"
OFF_VERTS = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
OFF_FACES = "3 0 1 2\n3 0 2 3\n"


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (
            "OFF\n5 2 0\n" + OFF_VERTS + OFF_FACES,
            r"promises 5 vertices and 2 faces, i\.e\. 7 records, but the file holds 6",
        ),
        ("OFF\n4 3 0\n" + OFF_VERTS + OFF_FACES, r"promises 4 vertices and 3 faces, .* holds 6"),
        ("OFF\n3 2 0\n" + OFF_VERTS + OFF_FACES, r"promises 3 vertices and 2 faces, .* holds 6"),
        ("OFF\n4 1 0\n" + OFF_VERTS + OFF_FACES, r"promises 4 vertices and 1 faces, .* holds 6"),
        (
            OFF_HEAD + "0 0 0\n1 0 0\n1 1 0\n" + OFF_FACES,
            r"promises 4 vertices and 2 faces, .* holds 5 \(4 vertices and 1 faces",
        ),
        (
            OFF_HEAD + OFF_VERTS + OFF_FACES + "3 1 2 3\n",
            r"promises 4 vertices and 2 faces, .* holds 7",
        ),
        (
            OFF_HEAD + OFF_VERTS + "3 0 1 2\n2 0 2\n",
            r"line 8: a face needs at least 3 vertex indices, got 2",
        ),
        (
            OFF_HEAD + OFF_VERTS + "3 0 1 2\n4 0 2 3\n",
            r"line 8: the face count says 4 indices but the record holds 3",
        ),
        (
            OFF_HEAD + OFF_VERTS + "3 0 1 2\n3 0 2 3 1 1\n",
            r"line 8: the face count says 3 indices but the record holds 5",
        ),
        (
            OFF_HEAD + OFF_VERTS + "3 0 1 2\n3 0 2 x\n",
            r"line 8: a face record is 'k i_1 \.\.\. i_k",
        ),
        (
            OFF_HEAD + "0 0 0\n1 0\n1 1 0\n0 1 0\n" + OFF_FACES,
            r"line 4: a vertex record needs x y z, got '1 0'",
        ),
        (
            OFF_HEAD + "0 0 0\n1 0 y\n1 1 0\n0 1 0\n" + OFF_FACES,
            r"line 4: vertex coordinates must be numbers",
        ),
        ("OFF\n4 two\n" + OFF_VERTS + OFF_FACES, r"line 2: the OFF counts line must be"),
        ("OFF\n", r"ends before its counts line"),
        ("OFF BINARY\n" + OFF_VERTS, r"binary OFF is not supported"),
    ],
)
def test_off_that_disagrees_with_its_header(tmp_path, data, match):
    with pytest.raises(MeshError, match=r"bad\.off: .*" + match):
        ng.load_mesh(write(tmp_path, "bad.off", data))


PLY_VERTS = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n"


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (
            ply_header("ascii", 5, 2) + PLY_VERTS + "3 0 1 2\n3 0 2 3\n",
            r"declares 7 records \(5 vertex, 2 face\), but the file holds 6 data lines",
        ),
        (
            ply_header("ascii", 4, 3) + PLY_VERTS + "3 0 1 2\n3 0 2 3\n",
            r"declares 7 records \(4 vertex, 3 face\), .* holds 6",
        ),
        (
            ply_header("ascii", 4, 1) + PLY_VERTS + "3 0 1 2\n3 0 2 3\n",
            r"declares 5 records .* holds 6",
        ),
        (
            ply_header("ascii", 4, 2) + "0 0 0\n1 0 0\n1 1 0\n3 0 1 2\n3 0 2 3\n",
            r"declares 6 records .* holds 5",
        ),
        (
            ply_header("ascii", 4, 2) + PLY_VERTS + "3 0 1 2\n2 0 2\n",
            r"1 faces have fewer than 3 vertex indices, at faces \[1\]",
        ),
        (
            ply_header("ascii", 4, 2) + PLY_VERTS + "3 0 1 2\n4 0 2 3\n",
            r"declares 4 vertex, 2 face, but the data does not hold them .*row 1",
        ),
        (
            ply_header("ascii", 4, 2) + PLY_VERTS + "3 0 1 2\n3 0 2 3 1\n",
            r"declares 4 vertex, 2 face, but the data does not hold them .*row 1",
        ),
        (binary_ply("<")[:-5], r"declares 4 vertex, 2 face, but the data does not hold them"),
        (binary_ply(">", tail=b"\x00" * 13), r"in 74 bytes, but 13 more bytes follow them"),
        (
            binary_ply("<", faces=[[0, 1, 2]]) + struct.pack("<B2i", 2, 0, 2),
            r"in 61 bytes, but 9 more",
        ),
    ],
)
def test_ply_that_disagrees_with_its_header(tmp_path, data, match):
    with pytest.raises(MeshError, match=r"bad\.ply: .*" + match):
        ng.load_mesh(write(tmp_path, "bad.ply", data))


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3\n",
            r"line 6: a face needs at least 3 vertex indices, got 2",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf\n",
            r"line 6: a face needs at least 3 vertex indices, got 0",
        ),
    ],
)
def test_obj_face_with_fewer_than_three_corners(tmp_path, data, match):
    with pytest.raises(MeshError, match=r"bad\.obj: " + match):
        ng.load_mesh(write(tmp_path, "bad.obj", data))


UNREFERENCED = {  # vertex 1 at (9, 9, 9) is used by no face
    "off": "OFF\n5 2 0\n0 0 0\n9 9 9\n1 0 0\n1 1 0\n0 1 0\n3 0 2 3\n3 0 3 4\n",
    "ply": ply_header("ascii", 5, 2) + "0 0 0\n9 9 9\n1 0 0\n1 1 0\n0 1 0\n3 0 2 3\n3 0 3 4\n",
    "obj": "v 0 0 0\nv 9 9 9\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 3 4\nf 1 4 5\n",
}


@pytest.mark.parametrize("suffix", sorted(UNREFERENCED))
def test_unreferenced_vertices_get_the_same_answer_in_every_format(tmp_path, suffix):
    path = write(tmp_path, f"unused.{suffix}", UNREFERENCED[suffix])
    with pytest.raises(MeshError, match=r"1 vertices are used by no face, at vertices \[1\]"):
        ng.load_mesh(path)
    with pytest.warns(MeshWarning, match="dropped 1 unreferenced vertices"):
        mesh = ng.load_mesh(path, repair=True)
    assert np.array_equal(mesh.vertices, SQUARE_V) and np.array_equal(mesh.faces, SQUARE_F)


# An L-shaped hexagon, non-convex at (1, 1): its fan from (0, 0) covers it exactly, its fan from
# (2, 1) folds over (the first triangle of that fan turns clockwise).
L_SHAPE = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]], float)
FOLDED = np.roll(L_SHAPE, -2, axis=0)


def _rows(v, prefix=""):
    return "".join(f"{prefix}{x} {y} {z}\n" for x, y, z in v)


NON_CONVEX = {
    "off": lambda v: "OFF\n6 1 0\n" + _rows(v) + "6 0 1 2 3 4 5\n",
    "ply": lambda v: ply_header("ascii", 6, 1) + _rows(v) + "6 0 1 2 3 4 5\n",
    "obj": lambda v: _rows(v, "v ") + "f 1 2 3 4 5 6\n",
}


@pytest.mark.parametrize("suffix", sorted(NON_CONVEX))
def test_folded_fans_of_non_convex_polygons_are_warned_in_every_format(tmp_path, suffix):
    path = write(tmp_path, f"l.{suffix}", NON_CONVEX[suffix](FOLDED))
    with pytest.warns(MeshWarning) as record:
        folded = ng.load_mesh(path)
    messages = [str(w.message) for w in record]
    assert any(
        "1 polygons are not convex" in m and "fans of triangles overlap" in m for m in messages
    )
    assert folded.area > 3.0  # the overlap is counted twice
    # The fan from (0, 0) covers the L exactly (area 3), and nothing is warned.
    mesh = load_strictly(write(tmp_path, f"ok.{suffix}", NON_CONVEX[suffix](L_SHAPE)))
    assert mesh.n_faces == 4 and mesh.area == pytest.approx(3.0, rel=1e-15)


# ---------------------------------------------------------------------------------------------
# Data that is not what the name says, and paths that are not files


def test_gzip_data_in_a_plain_off(tmp_path):
    path = write(tmp_path, "packed.off", gzip.compress(VALID["plain.off"].encode()))
    with pytest.raises(
        MeshError, match=r"packed\.off: the data is gzip-compressed .* packed\.off\.gz"
    ):
        ng.load_mesh(path)


@pytest.mark.parametrize(("suffix", "key"), [("off", "plain.off"), ("obj", "plain.obj")])
@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-le", "utf-16-be"])
def test_utf16_text(tmp_path, suffix, key, encoding):
    path = write(tmp_path, f"wide.{suffix}", VALID[key].encode(encoding))
    with pytest.raises(MeshError, match=rf"wide\.{suffix}: the data is UTF-16 text"):
        ng.load_mesh(path)


@pytest.mark.parametrize(("suffix", "key"), [("off", "plain.off"), ("obj", "plain.obj")])
def test_digits_of_other_scripts_are_not_numbers(tmp_path, suffix, key):
    # float("\u0661") (ARABIC-INDIC DIGIT ONE) is 1.0 in Python: the readers must not agree.
    lines = VALID[key].splitlines()
    row = next(i for i, line in enumerate(lines) if line in ("0 0 0", "v 0 0 0"))
    lines[row] = lines[row].replace("0", "\u0661", 1)
    path = write(tmp_path, f"digits.{suffix}", "\n".join(lines).encode())
    with pytest.raises(MeshError, match=rf"digits\.{suffix}: line {row + 1}: .*not ASCII"):
        ng.load_mesh(path)


def test_latin1_comments_are_read(tmp_path):
    data = "# caf\xe9\n".encode("latin-1") + VALID["plain.obj"].encode()
    assert np.array_equal(load_strictly(write(tmp_path, "latin.obj", data)).faces, SQUARE_F)
    data = b"OFF\n# \xe9t\xe9\n" + VALID["plain.off"][4:].encode()
    assert np.array_equal(load_strictly(write(tmp_path, "latin.off", data)).faces, SQUARE_F)


def test_dev_null_is_not_a_regular_file():
    with pytest.raises(MeshError, match="/dev/null: is a character device, not a regular file"):
        ng.load_mesh("/dev/null")


def test_a_fifo_is_refused_without_opening_it(tmp_path):
    fifo = tmp_path / "pipe.off"
    os.mkfifo(fifo)
    # Opening a FIFO with no writer would block: the check must come from stat alone.
    with pytest.raises(MeshError, match=r"pipe\.off: is a FIFO \(named pipe\), not a regular file"):
        ng.load_mesh(fifo)


def test_a_folder_and_a_missing_file(tmp_path):
    with pytest.raises(MeshError, match="is a folder, not a mesh file"):
        ng.load_mesh(tmp_path)
    with pytest.raises(MeshError, match=r"nothing\.off: no such file"):
        ng.load_mesh(tmp_path / "nothing.off")


# ---------------------------------------------------------------------------------------------
# Strict is not brittle: every mesh of the shared data loads as it did

BASELINE = json.loads((Path(__file__).parent / "data" / "mesh_baseline.json").read_text())

#: Results that changed on purpose, and why.
INTENDED = {
    ("models/defective/horse5.off", "repaired"): "repair=True now flips the 108 reversed faces",
}


def _describe(load):
    try:
        mesh = load()
    except MeshError as exc:
        return {"error": str(exc)}

    def digest(array):
        shape = "x".join(str(n) for n in array.shape)
        return f"{shape} {hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()}"

    return {"vertices": digest(mesh.vertices), "faces": digest(mesh.faces)}


@pytest.mark.slow
def test_every_shared_mesh_loads_as_before(shared):
    root = shared()
    assert len(BASELINE) == 241
    for relative, expected in BASELINE.items():
        path = root / relative
        # Repair is checked on the models (where it changes something), to keep CI short.
        modes = (
            (("raw", False), ("repaired", True))
            if relative.startswith("models/")
            else (("raw", False),)
        )
        for mode, repair in modes:
            want = (
                expected["repaired"]
                if repair
                else {k: expected[k] for k in expected if k != "repaired"}
            )
            got = _describe(lambda p=path, r=repair: load_quietly(p, repair=r))
            if "error" in got:
                got["error"] = got["error"].replace(str(path), "<path>")
            if (relative, mode) in INTENDED:
                assert got["vertices"] == want["vertices"] and got["faces"] != want["faces"]
            else:
                assert got == want, (relative, mode)


def test_obj_relative_indices_count_from_the_face_not_the_end(tmp_path):
    # Vertex records after a face do not change what its -1 means.
    mesh = load_strictly(write(tmp_path, "late.obj", VALID["negative.obj"]))
    assert np.array_equal(mesh.faces, SQUARE_F)
    bad = "f -1 -2 -3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
    with pytest.raises(
        MeshError, match=r"line 1: the relative index -1 reaches before the first v"
    ):
        ng.load_mesh(write(tmp_path, "early.obj", bad))


def test_to_trimesh_gives_an_editable_copy():
    mesh = ng.Mesh(SQUARE_V, SQUARE_F)
    tm = mesh.to_trimesh()
    tm.vertices[0] = [5.0, 5.0, 5.0]
    assert np.array_equal(mesh.vertices, SQUARE_V)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: ng.load_mesh(None), "load_mesh: path must be a str or os.PathLike"),
        (lambda: ng.load_mesh(b"x.off"), "load_mesh: path must be a str or os.PathLike"),
        (lambda: ng.load_mesh("x.off", repair=1), "repair must be True or False, got 1"),
        (lambda: ng.clean_mesh(SQUARE_V, SQUARE_F, orient="yes"), "orient must be True or False"),
    ],
)
def test_bad_arguments_are_mesh_errors(call, match):
    with pytest.raises(MeshError, match=match):
        call()


def _ascii_stl():
    import trimesh

    return trimesh.Trimesh(SQUARE_V, SQUARE_F, process=False).export(file_type="stl_ascii")


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (
            lambda lines: lines[:4] + [lines[3]] + lines[4:],
            r"after 0 complete facets, the 'facet' at line 2",
        ),
        (lambda lines: lines[:3] + lines[4:], r"after 0 complete facets, the 'facet' at line 2"),
        (lambda lines: lines[:9] + lines[10:], r"after 1 complete facets, the 'facet' at line 9"),
        (lambda lines: lines[:-3], r"after 2 complete facets, the file ends inside a facet"),
    ],
)
def test_ascii_stl_with_a_line_missing_or_doubled(tmp_path, edit, match):
    lines = _ascii_stl().split("\n")
    path = write(tmp_path, "bad.stl", "\n".join(edit(lines)))
    with pytest.raises(MeshError, match=r"bad\.stl: not a readable ASCII STL: " + match):
        ng.load_mesh(path)
