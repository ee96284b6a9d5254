"""The data-set scripts: help, safe extraction, conversion, idempotence, downloads, errors.

No test touches the network: downloads are served by an `http.server` on 127.0.0.1 in a thread
(honouring ``Range``, able to cut a transfer short or answer an HTML page); archives are built
here from tiny meshes. Command-line failures must print one line on stderr, exit with status 2
and leave nothing half-written. Where ../shared/data is present, its SHREC 2007 and PSB
development copies are converted into tmp_path (never into the repository).
"""

from __future__ import annotations

import csv
import gzip
import hashlib
import importlib
import io
import shutil
import socket
import stat
import subprocess
import sys
import tarfile
import threading
import zipfile
from dataclasses import replace
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest
from conftest import shared_path

import nodalgraph as ng

SCRIPTS_DIR = Path(__file__).resolve().parents[1] / "datasets_scripts"
sys.path.insert(0, str(SCRIPTS_DIR))
dc = importlib.import_module("_common")
NAMES = ("shrec07_watertight", "psb_segmentation", "tosca", "mcgill", "shrec11_nonrigid", "faust")
SCRIPTS = {name: importlib.import_module(name) for name in NAMES}

# A closed, manifold tetrahedron: 4 vertices, 4 faces, consistently oriented.
TETRA_V = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
TETRA_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def off_text(scale: float = 1.0) -> str:
    rows = "\n".join(" ".join(f"{x:.6f}" for x in v) for v in TETRA_V * scale)
    faces = "\n".join("3 " + " ".join(map(str, f)) for f in TETRA_F)
    return f"OFF\n4 4 0\n{rows}\n{faces}\n"


def ply_bytes(scale: float = 1.0) -> bytes:
    rows = "\n".join(" ".join(f"{x:.6f}" for x in v) for v in TETRA_V * scale)
    faces = "\n".join("3 " + " ".join(map(str, f)) for f in TETRA_F)
    header = (
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
    )
    return (header + rows + "\n" + faces + "\n").encode()


def make_zip(path: Path, members: dict[str, bytes | str]) -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return path


def make_tar(path: Path, members: dict[str, bytes | str]) -> Path:
    with tarfile.open(path, "w:gz") as archive:
        for name, data in members.items():
            data = data.encode() if isinstance(data, str) else data
            info = tarfile.TarInfo(name)
            info.size = len(data)
            archive.addfile(info, io.BytesIO(data))
    return path


def make_archive(kind: str, path: Path, members: dict[str, bytes | str]) -> Path:
    return (
        make_zip(path.with_suffix(".zip"), members)
        if kind == "zip"
        else make_tar(path.with_suffix(".tar.gz"), members)
    )


def run_script(name: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPTS_DIR / f"{name}.py"), *args],
        capture_output=True,
        text=True,
        cwd=SCRIPTS_DIR.parent,
        timeout=60,
    )


def labels_of(folder: Path) -> list[dict[str, str]]:
    with open(folder / "labels.csv", newline="") as handle:
        return list(csv.DictReader(handle))


def tree(folder: Path) -> dict[str, tuple[int, bytes]]:
    """Every file under ``folder``: modification time (ns) and bytes."""
    return {
        p.relative_to(folder).as_posix(): (p.stat().st_mtime_ns, p.read_bytes())
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


# --------------------------------------------------------------------------------------------
# --help


@pytest.mark.parametrize("name", NAMES)
def test_help_states_licence_citation_and_options(name):
    result = run_script(name, "--help")
    assert result.returncode == 0, result.stderr
    for needed in ("--root", "--from", "Licence:", "Cite:", "Home page:"):
        assert needed in result.stdout, f"{name} --help lacks {needed!r}"
    dataset = SCRIPTS[name].DATASET if name != "tosca" else SCRIPTS[name].HIGH
    flat = " ".join(result.stdout.split())  # undo the epilog's line wrapping
    assert " ".join(dataset.citation[:40].split()) in flat
    assert " ".join(dataset.licence[:40].split()) in flat


# --------------------------------------------------------------------------------------------
# Safe extraction


def _unsafe_zip(path: Path, kind: str, outside: Path) -> Path:
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("pkg/good/1.off", off_text())  # safe members first: nothing may land
        if kind == "dotdot":
            archive.writestr("pkg/../../evil.txt", "x")
        elif kind == "absolute":
            archive.writestr(str(outside / "evil.txt"), "x")
        elif kind == "symlink":
            info = zipfile.ZipInfo("pkg/link")
            info.external_attr = (stat.S_IFLNK | 0o777) << 16
            archive.writestr(info, str(outside))
        elif kind == "device":
            info = zipfile.ZipInfo("pkg/dev")
            info.external_attr = (stat.S_IFCHR | 0o600) << 16
            archive.writestr(info, "")
    return path


def _unsafe_tar(path: Path, kind: str, outside: Path) -> Path:
    with tarfile.open(path, "w") as archive:
        good = off_text().encode()
        info = tarfile.TarInfo("pkg/good/1.off")
        info.size = len(good)
        archive.addfile(info, io.BytesIO(good))
        info = tarfile.TarInfo(
            {
                "dotdot": "pkg/../../evil.txt",
                "absolute": str(outside / "evil.txt"),
                "symlink": "pkg/link",
                "hardlink": "pkg/hard",
                "device": "pkg/dev",
            }[kind]
        )
        if kind == "symlink":
            info.type, info.linkname = tarfile.SYMTYPE, str(outside)
        elif kind == "hardlink":
            info.type, info.linkname = tarfile.LNKTYPE, "../../etc/passwd"
        elif kind == "device":
            info.type = tarfile.CHRTYPE
        data = b"x" if info.type == tarfile.REGTYPE else b""
        info.size = len(data)
        archive.addfile(info, io.BytesIO(data))
    return path


@pytest.mark.parametrize(
    "fmt, kind",
    [
        ("zip", "dotdot"),
        ("zip", "absolute"),
        ("zip", "symlink"),
        ("zip", "device"),
        ("tar", "dotdot"),
        ("tar", "absolute"),
        ("tar", "symlink"),
        ("tar", "hardlink"),
        ("tar", "device"),
    ],
)
def test_unsafe_member_refuses_whole_archive_before_writing(tmp_path, fmt, kind):
    outside = tmp_path / "outside"
    outside.mkdir()
    work = tmp_path / "work"
    work.mkdir()
    archive = (_unsafe_zip if fmt == "zip" else _unsafe_tar)(
        work / f"bad.{'zip' if fmt == 'zip' else 'tar'}", kind, outside
    )
    target = work / "target"
    with pytest.raises(dc.UnsafeArchiveError, match="refusing|outside") as error:
        dc.safe_extract(archive, target)
    fragment = {
        "dotdot": "with '..'",
        "absolute": "absolute path",
        "symlink": "symbolic link",
        "hardlink": "hard link",
        "device": "device file",
    }[kind]
    assert fragment in str(error.value)
    assert not target.exists() and not (work / "target.partial").exists()
    assert list(outside.iterdir()) == []
    assert sorted(p.name for p in tmp_path.rglob("evil.txt")) == []


def test_unsafe_archive_through_the_script_writes_nothing(tmp_path, capsys):
    archive = _unsafe_zip(tmp_path / "evil.zip", "dotdot", tmp_path)
    root = tmp_path / "root"
    status = SCRIPTS["shrec07_watertight"].main(["--root", str(root), "--from", str(archive)])
    assert status == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "climbs out of the target with '..'" in err
    assert not root.exists()  # not even the --root folder it would have created
    assert not (tmp_path / "evil.txt").exists()


def test_tar_without_extraction_filters_is_refused_clearly(tmp_path, monkeypatch):
    # Python 3.10 before 3.10.12 and 3.11 before 3.11.4 lack PEP 706's filters.
    archive = make_tar(tmp_path / "w.tar.gz", {"m/1.off": off_text()})
    monkeypatch.delattr(tarfile, "data_filter")
    with pytest.raises(dc.DatasetError, match=r"PEP 706: Python 3\.10\.12, 3\.11\.4"):
        dc.safe_extract(archive, tmp_path / "out")
    assert list(tmp_path.iterdir()) == [archive]


@pytest.mark.parametrize("fmt", ["zip", "tar"])
def test_safe_extract_nested_folders_roundtrip(tmp_path, fmt):
    members = {"a/b/c/1.off": off_text(), "a/top.txt": "top", "a/b/2.off": off_text(2.0)}
    archive = make_archive(fmt, tmp_path / "ok", members)
    target = dc.safe_extract(archive, tmp_path / "out")
    for name, data in members.items():
        assert (target / name).read_text() == data


# --------------------------------------------------------------------------------------------
# --from on small archives, one per script


def _check_layout(folder: Path, expected: dict[str, str]) -> list[dict[str, str]]:
    """labels.csv lists exactly ``expected`` {model_id: class}; every mesh loads."""
    rows = labels_of(folder)
    assert {row["model_id"]: row["class_name"] for row in rows} == expected
    for row in rows:
        mesh = ng.load_mesh(folder / row["file"])
        assert (mesh.n_vertices, mesh.n_faces) == (4, 4)
    return rows


@pytest.mark.parametrize("fmt", ["zip", "tar"])
def test_shrec07_from_archive(tmp_path, fmt):
    archive = make_archive(
        fmt,
        tmp_path / "watertight",
        {"db/models/1.off": off_text(), "db/models/21.off": off_text(), "db/x/261.off": off_text()},
    )
    folder = dc.build(SCRIPTS["shrec07_watertight"].DATASET, tmp_path / "r", archive)
    _check_layout(folder, {"1": "human", "21": "cup", "261": "spring"})
    assert "Giorgi" in (folder / "SOURCE.txt").read_text()


def test_shrec07_rejects_ids_outside_the_set(tmp_path):
    archive = make_zip(tmp_path / "w.zip", {"m/401.off": off_text()})
    with pytest.raises(dc.DatasetError, match="outside 1-400"):
        dc.build(SCRIPTS["shrec07_watertight"].DATASET, tmp_path / "r", archive)


def _psb_members(seg_lines: int = 4) -> dict[str, str]:
    seg = "\n".join(str(i % 2) for i in range(seg_lines)) + "\n"
    return {
        "MeshsegBenchmark-1.0/data/off/1.off": off_text(),
        "MeshsegBenchmark-1.0/data/off/262.off": off_text(),  # a spring: no segmentation
        "MeshsegBenchmark-1.0/data/seg/Benchmark/1/1_0.seg": seg,
        "MeshsegBenchmark-1.0/data/seg/Benchmark/1/1_10.seg": seg,
        "MeshsegBenchmark-1.0/data/seg/Benchmark/1/1_2.seg": seg,
        "MeshsegBenchmark-1.0/data/seg/RandCuts/1/1_0.seg": seg,  # an algorithm's, not human
    }


@pytest.mark.parametrize("fmt", ["zip", "tar"])
def test_psb_from_archive(tmp_path, fmt):
    archive = make_archive(fmt, tmp_path / "psb", _psb_members())
    folder = dc.build(SCRIPTS["psb_segmentation"].DATASET, tmp_path / "r", archive)
    rows = _check_layout(folder, {"1": "human"})
    assert rows[0]["n_segmentations"] == "3"
    segs = sorted(p.name for p in (folder / "segmentations" / "1").iterdir())
    assert segs == ["1_0.seg", "1_10.seg", "1_2.seg"]


def test_psb_rejects_segmentation_of_another_mesh(tmp_path):
    archive = make_zip(tmp_path / "psb.zip", _psb_members(seg_lines=5))
    with pytest.raises(dc.DatasetError, match="5 labels but mesh 1.off of model 1 has 4 faces"):
        dc.build(SCRIPTS["psb_segmentation"].DATASET, tmp_path / "r", archive)


def _vert_tri(scale: float) -> tuple[str, str]:
    vert = "\n".join(" ".join(f"{x:.17g}" for x in v) for v in TETRA_V * scale + 0.1)
    tri = "\n".join(" ".join(str(i + 1) for i in f) for f in TETRA_F)  # 1-based, as TOSCA
    return vert + "\n", tri + "\n"


@pytest.mark.parametrize("fmt", ["zip", "tar"])
def test_tosca_from_archive_converts_vert_tri(tmp_path, fmt):
    members = {}
    for name, scale in (("cat0", 1.0), ("cat10", 1.0 / 3.0), ("wolf2", 2.0)):
        members[f"toscahires-asci/{name}.vert"], members[f"toscahires-asci/{name}.tri"] = _vert_tri(
            scale
        )
    archive = make_archive(fmt, tmp_path / "tosca", members)
    folder = dc.build(SCRIPTS["tosca"].HIGH, tmp_path / "r", archive)
    rows = _check_layout(folder, {"cat0": "cat", "cat10": "cat", "wolf2": "wolf"})
    assert [row["model_id"] for row in rows] == ["cat0", "cat10", "wolf2"]  # numeric order
    mesh = ng.load_mesh(folder / "meshes" / "cat10.off")
    # %.9g keeps 9 significant digits: relative error below 5e-9 of each coordinate.
    np.testing.assert_allclose(mesh.vertices, TETRA_V / 3.0 + 0.1, rtol=5e-9, atol=0)
    np.testing.assert_array_equal(mesh.faces, TETRA_F)


def test_tosca_rejects_out_of_range_indices(tmp_path):
    vert, _ = _vert_tri(1.0)
    archive = make_zip(tmp_path / "t.zip", {"cat0.vert": vert, "cat0.tri": "1 2 9\n"})
    with pytest.raises(dc.DatasetError, match="neither 0- nor 1-based"):
        dc.build(SCRIPTS["tosca"].HIGH, tmp_path / "r", archive)


@pytest.mark.parametrize("fmt", ["zip", "tar"])
def test_mcgill_from_archive_classes_by_folder(tmp_path, fmt):
    archive = make_archive(
        fmt,
        tmp_path / "mcgill",
        {
            "benchMark/ants/Mesh/b1.ply.gz": gzip.compress(ply_bytes(), mtime=0),
            "benchMark/teddy-bears/b1.ply": ply_bytes(),
            "benchMark/Four-Limbs/m3.ply": ply_bytes(),
        },
    )
    folder = dc.build(SCRIPTS["mcgill"].DATASET, tmp_path / "r", archive)
    _check_layout(folder, {"ant_b1": "ant", "teddy_b1": "teddy", "fourlimb_m3": "fourlimb"})


def test_mcgill_mesh_without_category_is_an_error(tmp_path):
    archive = make_zip(tmp_path / "m.zip", {"stuff/b1.ply": ply_bytes()})
    with pytest.raises(dc.DatasetError, match="no category folder"):
        dc.build(SCRIPTS["mcgill"].DATASET, tmp_path / "r", archive)


def test_mcgill_discovers_archives_on_the_home_page(http_files, monkeypatch):
    page = (
        '<a href="ants/ants_ply.tar.gz">ants</a> <a href="paper.pdf">p</a>'
        '<a href="/~shape/hands/hands_im.tar.gz">voxels</a>'
        '<a href="manifold/crabs_manifold.zip">crabs</a>'
    )
    url = http_files.serve("/benchMark/", page.encode(), content_type="text/html")
    monkeypatch.setattr(SCRIPTS["mcgill"], "HOMEPAGE", url)
    sources = SCRIPTS["mcgill"].discover()
    assert [s.urls[0] for s in sources] == [
        http_files.url("/benchMark/manifold/crabs_manifold.zip")
    ]


def test_shrec11_from_nested_archive(tmp_path):
    cla = "PSB 1\n2 3\n\nalien 0 2\n0\n2\n\nants 0 1\n1\n"
    inner = io.BytesIO()
    with zipfile.ZipFile(inner, "w") as archive:
        for i in range(3):
            archive.writestr(f"SHREC11_test_database_new/T{i}.off", off_text())
        archive.writestr("SHREC11_test_database_new/test.cla", cla)
    outer = make_zip(
        tmp_path / "page.zip", {"page/SHREC11_test_database_new.zip": inner.getvalue()}
    )
    folder = dc.build(SCRIPTS["shrec11_nonrigid"].DATASET, tmp_path / "r", outer)
    _check_layout(folder, {"0": "alien", "1": "ants", "2": "alien"})
    assert (folder / "meshes" / "T2.off").is_file()


def test_shrec11_cla_counts_must_add_up(tmp_path):
    path = tmp_path / "bad.cla"
    path.write_text("PSB 1\n1 3\nalien 0 2\n0\n1\n")
    with pytest.raises(dc.DatasetError, match="announces 3 models"):
        SCRIPTS["shrec11_nonrigid"].read_cla(path)


def test_faust_from_archive_and_manual_instructions(tmp_path):
    archive = make_zip(
        tmp_path / "MPI-FAUST.zip",
        {
            "MPI-FAUST/training/registrations/tr_reg_000.ply": ply_bytes(),
            "MPI-FAUST/training/registrations/tr_reg_037.ply": ply_bytes(),
            "MPI-FAUST/training/scans/tr_scan_000.ply": ply_bytes(),
        },
    )
    folder = dc.build(SCRIPTS["faust"].DATASET, tmp_path / "r", archive)
    rows = _check_layout(folder, {"tr_reg_000": "subject_0", "tr_reg_037": "subject_3"})
    assert [row["pose"] for row in rows] == ["0", "7"]

    result = run_script("faust", "--root", str(tmp_path / "r2"))
    assert result.returncode == 2
    assert "MPI-FAUST.zip" in result.stderr and "--from" in result.stderr
    assert not (tmp_path / "r2" / "faust").exists()


def test_from_folder_with_archive_inside(tmp_path):
    downloads = tmp_path / "downloads_by_hand"
    downloads.mkdir()
    make_zip(
        downloads / "MPI-FAUST.zip",
        {"MPI-FAUST/training/registrations/tr_reg_005.ply": ply_bytes()},
    )
    folder = dc.build(SCRIPTS["faust"].DATASET, tmp_path / "r", downloads)
    assert [row["model_id"] for row in labels_of(folder)] == ["tr_reg_005"]


def test_from_missing_or_not_an_archive(tmp_path):
    dataset = SCRIPTS["faust"].DATASET
    with pytest.raises(dc.DatasetError, match="no such file"):
        dc.build(dataset, tmp_path / "r", tmp_path / "nope.zip")
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(dc.DatasetError, match="not a zip or tar"):
        dc.build(dataset, tmp_path / "r", tmp_path / "notes.txt")


# --------------------------------------------------------------------------------------------
# Idempotence


def test_rerun_is_idempotent_and_rebuild_deterministic(tmp_path, capsys):
    archive = make_zip(tmp_path / "w.zip", {"m/1.off": off_text(), "m/41.off": off_text()})
    root = tmp_path / "r"
    dataset = SCRIPTS["shrec07_watertight"].DATASET
    folder = dc.build(dataset, root, archive)
    before = tree(root)
    assert dc.build(dataset, root, archive) == folder
    assert "already complete" in capsys.readouterr().out
    assert tree(root) == before  # not one file rewritten

    dc.build(dataset, root, archive, force=True)
    assert (folder / "MANIFEST").read_bytes() == before[f"{dataset.name}/MANIFEST"][1]

    (folder / "meshes" / "41.off").unlink()  # a damaged copy is rebuilt, not trusted
    dc.build(dataset, root, archive)
    assert (folder / "meshes" / "41.off").read_text() == off_text()
    assert not (root / "downloads").exists()  # the scratch unpacking is cleaned up

    # A corrected archive under the same name is unpacked afresh, not served from a stale copy.
    make_zip(archive, {"m/1.off": off_text(), "m/41.off": off_text(), "m/61.off": off_text()})
    dc.build(dataset, root, archive, force=True)
    assert [row["class_name"] for row in labels_of(folder)] == ["human", "glasses", "airplane"]


def test_from_inside_the_output_folder_is_refused(tmp_path):
    dataset = SCRIPTS["shrec07_watertight"].DATASET
    inside = tmp_path / dataset.name / "incoming"
    inside.mkdir(parents=True)
    with pytest.raises(dc.DatasetError, match="inside the output folder"):
        dc.build(dataset, tmp_path, inside)


# --------------------------------------------------------------------------------------------
# Command-line errors: one line on stderr, status 2, nothing half-written


def _bad_tosca(tmp_path: Path) -> Path:
    vert, tri = _vert_tri(1.0)
    return make_zip(
        tmp_path / "t.zip",
        {"cat0.vert": vert, "cat0.tri": tri, "cat1.vert": vert, "cat1.tri": "1 2 9\n"},
    )


@pytest.mark.parametrize(
    "case, expected",
    [
        ("missing_from", "no such file or folder"),
        ("from_not_an_archive", "not a zip or tar archive"),
        ("root_is_a_file", "is a file; pass a folder"),
        ("root_under_a_file", "is a file; pass a folder"),
        ("conversion_fails", "neither 0- nor 1-based"),
        ("collection_fails", "no models found"),
    ],
)
def test_command_line_error_is_one_line_and_leaves_nothing(tmp_path, capsys, case, expected):
    root = tmp_path / "root"
    source = {
        "missing_from": tmp_path / "nope.zip",
        "from_not_an_archive": tmp_path / "notes.txt",
        "conversion_fails": _bad_tosca(tmp_path),
        "collection_fails": make_zip(tmp_path / "empty.zip", {"readme.txt": "no meshes"}),
    }.get(case, _bad_tosca(tmp_path))
    if case == "from_not_an_archive":
        source.write_text("x")
    if case == "root_is_a_file":
        root.write_text("a file")
    if case == "root_under_a_file":
        (tmp_path / "file").write_text("a file")
        root = tmp_path / "file" / "root"
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    status = SCRIPTS["tosca"].main(["--root", str(root), "--from", str(source), "--quiet"])
    err = capsys.readouterr().err
    assert status == 2
    assert len(err.splitlines()) == 1 and err.startswith("tosca.py: error: ") and expected in err
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before


@pytest.mark.parametrize("option", ["--root", "--from"])
def test_empty_path_is_a_usage_error(tmp_path, option):
    # An empty --root would otherwise mean the current folder.
    args = {"--root": str(tmp_path / "root"), "--from": str(tmp_path)}
    args[option] = ""
    result = run_script("faust", *(item for pair in args.items() for item in pair))
    assert result.returncode == 2
    assert result.stderr.startswith(f"faust.py: error: argument {option}: an empty path")
    assert len(result.stderr.splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


_LABELS = "model_id,file,class_name"
BAD_COPIES = {
    # name: (script, {file: content}, fragment of the one-line error)
    "id_not_an_integer": (
        "shrec07_watertight",
        {"labels.csv": f"{_LABELS}\nabc,m/1.off,human\n", "m/1.off": off_text()},
        "model_id: 'abc' is not an integer",
    ),
    "labels_not_utf8": (
        "shrec07_watertight",
        {"labels.csv": b"\xff\xfe\x00model_id\n"},
        "not a readable UTF-8 CSV file",
    ),
    "row_without_file": (
        "shrec07_watertight",
        {"labels.csv": f"{_LABELS}\n1,,human\n"},
        "line 2 has no file",
    ),
    "file_not_a_mesh": (
        "shrec07_watertight",
        {"labels.csv": f"{_LABELS}\n1,notes.txt,human\n", "notes.txt": "x"},
        "notes.txt is not an .off or .off.gz file",
    ),
    "count_not_an_integer": (
        "psb_segmentation",
        {
            "labels.csv": f"{_LABELS},n_segmentations\n1,m/1.off,human,x\n",
            "m/1.off": off_text(),
        },
        "n_segmentations: 'x' is not an integer",
    ),
    "mesh_of_random_bytes": (
        "psb_segmentation",
        {
            "data/off/1.off": np.random.default_rng(1).bytes(3000),
            "data/seg/Benchmark/1/1_0.seg": "0\n",
        },
        "1.off: not an OFF file",
    ),
    "broken_gzip": (
        "psb_segmentation",
        {"data/off/1.off.gz": b"not gzip", "data/seg/Benchmark/1/1_0.seg": "0\n"},
        "1.off.gz: unreadable",
    ),
    "cla_header_not_an_integer": (
        "shrec11_nonrigid",
        {"test.cla": "PSB 1\nx 3\n", "T0.off": off_text()},
        "header count: 'x' is not an integer",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_COPIES))
def test_bad_from_copy_is_one_clear_line(tmp_path, capsys, case):
    script, files, fragment = BAD_COPIES[case]
    copy = tmp_path / "copy"
    for name, content in files.items():
        (copy / name).parent.mkdir(parents=True, exist_ok=True)
        getattr(copy / name, "write_bytes" if isinstance(content, bytes) else "write_text")(content)
    root = tmp_path / "root"
    assert SCRIPTS[script].main(["--root", str(root), "--from", str(copy), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and fragment in err, err
    assert not root.exists()


def test_failed_rebuild_keeps_the_complete_copy(tmp_path, capsys):
    vert, tri = _vert_tri(1.0)
    good = make_zip(tmp_path / "good.zip", {"cat0.vert": vert, "cat0.tri": tri})
    root = tmp_path / "root"
    assert SCRIPTS["tosca"].main(["--root", str(root), "--from", str(good), "--quiet"]) == 0
    before = tree(root)
    args = ["--root", str(root), "--from", str(_bad_tosca(tmp_path)), "--force", "--quiet"]
    assert SCRIPTS["tosca"].main(args) == 2
    assert tree(root) == before  # the earlier copy, whole; no partial folder beside it


def test_ctrl_c_while_writing_exits_130_and_leaves_nothing(tmp_path, capsys):
    shrec = SCRIPTS["shrec07_watertight"]
    archive = make_zip(tmp_path / "w.zip", {"m/1.off": off_text(), "m/2.off": off_text()})

    def interrupted(mesh: Path, destination: Path) -> None:
        if destination.name == "2.off":  # the first mesh is written, the second never
            raise KeyboardInterrupt
        shutil.copyfile(mesh, destination)

    dataset = replace(
        shrec.DATASET,
        collect=lambda roots: [replace(m, writer=interrupted) for m in shrec.collect(roots)],
    )
    root = tmp_path / "root"
    argv = ["--root", str(root), "--from", str(archive), "--quiet"]
    assert dc.main_for(dataset, "SHREC 2007.", argv) == 130
    assert capsys.readouterr().err == "shrec07_watertight.py: interrupted\n"
    assert not root.exists()


def test_command_line_error_in_a_process(tmp_path):
    root = tmp_path / "root"
    archive = _bad_tosca(tmp_path)
    result = run_script("tosca", "--root", str(root), "--from", str(archive), "--quiet")
    assert result.returncode == 2
    assert len(result.stderr.splitlines()) == 1 and "neither 0- nor 1-based" in result.stderr
    assert not root.exists()


# --------------------------------------------------------------------------------------------
# Downloads from a local server


class _Server:
    """Files served on 127.0.0.1 with Range support and scripted misbehaviour."""

    def __init__(self):
        self.files: dict[str, tuple[bytes, str]] = {}
        self.cut_once: set[str] = set()  # send half the body, then drop the connection
        self.no_length: set[str] = set()  # no Content-Length (HTTP/1.0 style: end = close)
        self.ignore_range = False
        self.ranges: list[str | None] = []
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_GET(self):
                server.ranges.append(self.headers.get("Range"))
                if self.path not in server.files:
                    self.send_error(404, "Not Found")
                    return
                data, content_type = server.files[self.path]
                start, status = 0, 200
                header = self.headers.get("Range")
                if header and not server.ignore_range:
                    start = int(header.removeprefix("bytes=").split("-")[0])
                    if start >= len(data):
                        self.send_response(416)
                        self.send_header("Content-Range", f"bytes */{len(data)}")
                        self.send_header("Content-Length", "0")
                        self.end_headers()
                        return
                    status = 206
                body = data[start:]
                self.send_response(status)
                self.send_header("Content-Type", content_type)
                if status == 206:
                    self.send_header("Content-Range", f"bytes {start}-{len(data) - 1}/{len(data)}")
                if self.path not in server.no_length:
                    self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                if self.path in server.cut_once:
                    server.cut_once.discard(self.path)
                    self.wfile.write(body[: len(body) // 2])
                    self.wfile.flush()
                    self.close_connection = True
                    return
                self.wfile.write(body)
                if self.path in server.no_length:
                    self.close_connection = True

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.thread = threading.Thread(target=self.httpd.serve_forever, args=(0.05,), daemon=True)
        self.thread.start()

    def url(self, path: str) -> str:
        return f"http://127.0.0.1:{self.httpd.server_address[1]}{path}"

    def serve(self, path: str, data: bytes, content_type: str = "application/zip") -> str:
        self.files[path] = (data, content_type)
        return self.url(path)

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def http_files():
    server = _Server()
    yield server
    server.close()


def _payload(tmp_path: Path) -> bytes:
    """A zip of ~200 kB of incompressible bytes, so that half of it is a real truncation."""
    rng = np.random.default_rng(0)
    path = make_zip(
        tmp_path / "payload.zip", {"m/1.off": off_text(), "noise.bin": rng.bytes(200_000)}
    )
    return path.read_bytes()


def test_truncated_download_is_detected_then_resumed(tmp_path, http_files):
    data = _payload(tmp_path)
    url = http_files.serve("/data.zip", data)
    http_files.cut_once.add("/data.zip")
    source = dc.Source("data.zip", (url,))
    directory = tmp_path / "dl"
    with pytest.raises(dc.IncompleteDownloadError, match="run the script again to resume"):
        dc.download(source, directory, progress=False)
    assert not (directory / "data.zip").exists()  # a partial download never passes as complete
    part = directory / "data.zip.part"
    kept = part.read_bytes()
    assert 0 < len(kept) <= len(data) // 2 and data.startswith(kept)

    path = dc.download(source, directory, progress=False)
    assert path.read_bytes() == data
    assert http_files.ranges[-1] == f"bytes={len(kept)}-"  # resumed, not restarted
    assert not part.exists()
    digest = hashlib.sha256(data).hexdigest()
    assert dc.read_checksums(directory / "SHA256SUMS") == {"data.zip": digest}
    assert (directory / "SHA256SUMS").read_text() == f"{digest}  data.zip\n"  # sha256sum -c

    n_requests = len(http_files.ranges)
    dc.download(source, directory, progress=False)  # present and verified: no request
    assert len(http_files.ranges) == n_requests


def test_truncation_without_content_length_is_caught_by_the_archive_check(tmp_path, http_files):
    data = _payload(tmp_path)
    url = http_files.serve("/data.zip", data)
    http_files.no_length.add("/data.zip")
    http_files.cut_once.add("/data.zip")
    with pytest.raises(dc.IncompleteDownloadError, match="truncated or corrupt archive"):
        dc.download(dc.Source("data.zip", (url,)), tmp_path / "dl", progress=False)
    assert not (tmp_path / "dl" / "data.zip").exists()


def test_server_ignoring_range_restarts_cleanly(tmp_path, http_files):
    data = _payload(tmp_path)
    url = http_files.serve("/data.zip", data)
    http_files.ignore_range = True
    directory = tmp_path / "dl"
    directory.mkdir()
    (directory / "data.zip.part").write_bytes(b"junk from an earlier attempt")
    (directory / "data.zip.part.url").write_text(url)
    assert (
        dc.download(dc.Source("data.zip", (url,)), directory, progress=False).read_bytes() == data
    )


@pytest.mark.parametrize("part_bytes", ["complete", "longer"])
def test_part_the_server_cannot_resume_restarts_cleanly(tmp_path, http_files, part_bytes):
    # A run stopped between the last byte and the rename, or a part longer than the file: the
    # server answers 416 to the resume, and the file is fetched again from its first byte.
    data = _payload(tmp_path)
    url = http_files.serve("/data.zip", data)
    directory = tmp_path / "dl"
    directory.mkdir()
    part = data if part_bytes == "complete" else data + b"trailing junk"
    (directory / "data.zip.part").write_bytes(part)
    (directory / "data.zip.part.url").write_text(url)
    assert (
        dc.download(dc.Source("data.zip", (url,)), directory, progress=False).read_bytes() == data
    )
    assert http_files.ranges == [f"bytes={len(part)}-", None]
    assert sorted(p.name for p in directory.iterdir()) == ["SHA256SUMS", "data.zip"]


def test_download_differing_from_the_published_sha256_is_refused(tmp_path, http_files):
    data = _payload(tmp_path)
    url = http_files.serve("/data.zip", data)
    directory = tmp_path / "dl"
    wrong = "0" * 64
    with pytest.raises(dc.ChecksumError, match=f"expected sha256:{wrong} but got") as error:
        dc.download(dc.Source("data.zip", (url,), sha256=wrong), directory, progress=False)
    assert "the published one" in str(error.value)
    assert sorted(p.name for p in directory.iterdir()) == []  # no file, no part, no record

    right = hashlib.sha256(data).hexdigest()
    source = dc.Source("data.zip", (url,), sha256=right.upper())
    assert dc.download(source, directory, progress=False).read_bytes() == data
    assert not (directory / "SHA256SUMS").exists()  # a published sum is not recorded


def test_recorded_sha256_guards_later_downloads(tmp_path, http_files):
    data = _payload(tmp_path)
    url = http_files.serve("/data.zip", data)
    directory = tmp_path / "dl"
    source = dc.Source("data.zip", (url,))
    path = dc.download(source, directory, progress=False)  # records the checksum

    path.write_bytes(data[:-1] + bytes([data[-1] ^ 1]))  # damaged on disk: fetched again
    assert dc.download(source, directory, progress=False).read_bytes() == data

    path.unlink()  # the source now serves another file under the same name: refused
    http_files.serve(
        "/data.zip", make_zip(tmp_path / "other.zip", {"m/2.off": off_text()}).read_bytes()
    )
    with pytest.raises(dc.ChecksumError, match="recorded in .*SHA256SUMS by the first download"):
        dc.download(source, directory, progress=False)
    assert sorted(p.name for p in directory.iterdir()) == ["SHA256SUMS"]


def test_moved_offline_and_html_are_explained(tmp_path, http_files):
    directory = tmp_path / "dl"
    with pytest.raises(dc.DownloadError, match=r"HTTP 404 \(Not Found\): .*\(the URL has moved\)"):
        dc.download(dc.Source("a.zip", (http_files.url("/gone.zip"),)), directory, progress=False)
    html = http_files.serve("/login.zip", b"<html>sign in</html>", content_type="text/html")
    with pytest.raises(dc.DownloadError, match="HTML page instead of a.zip"):
        dc.download(dc.Source("a.zip", (html,)), directory, progress=False)
    with socket.socket() as sock:  # a port nobody listens on
        sock.bind(("127.0.0.1", 0))
        closed = f"http://127.0.0.1:{sock.getsockname()[1]}/a.zip"
    with pytest.raises(dc.DownloadError, match="You are offline, or the host is gone"):
        dc.download(dc.Source("a.zip", (closed,)), directory, progress=False)
    assert not (directory / "a.zip").exists()


def test_mirror_is_tried_when_the_first_address_fails(tmp_path, http_files):
    data = _payload(tmp_path)
    mirror = http_files.serve("/mirror/data.zip", data)
    source = dc.Source("data.zip", (http_files.url("/moved/data.zip"), mirror))
    assert dc.download(source, tmp_path / "dl", progress=False).read_bytes() == data


def test_script_downloads_unpacks_and_lays_out(tmp_path, http_files):
    archive = make_zip(tmp_path / "w.zip", {"w/1.off": off_text(), "w/399.off": off_text()})
    url = http_files.serve("/w.zip", archive.read_bytes())
    dataset = replace(SCRIPTS["shrec07_watertight"].DATASET, sources=(dc.Source("w.zip", (url,)),))
    folder = dc.build(dataset, tmp_path / "r", progress=False)
    _check_layout(folder, {"1": "human", "399": "fourleg"})
    assert (tmp_path / "r" / "downloads" / dataset.name / "SHA256SUMS").is_file()
    n_requests = len(http_files.ranges)
    dc.build(dataset, tmp_path / "r", progress=False)
    assert len(http_files.ranges) == n_requests  # idempotent: no second download


# --------------------------------------------------------------------------------------------
# The development copies in ../shared/data


@pytest.mark.slow
def test_shrec07_dev_copy(tmp_path):
    source = shared_path("shrec07_watertight_dev")
    module = SCRIPTS["shrec07_watertight"]
    status = module.main(["--root", str(tmp_path), "--from", str(source), "--quiet"])
    assert status == 0
    folder = tmp_path / "shrec07_watertight"
    rows = labels_of(folder)
    assert len(rows) == 200
    counts = {name: 0 for name in module.CLASSES}
    for row in rows:
        counts[row["class_name"]] += 1
        assert row["file"] == f"meshes/{row['model_id']}.off.gz"  # kept gzip-compressed
    assert counts == {name: 10 for name in module.CLASSES}
    # One model of each class loads (all 200 would cost ~20 s of trimesh parsing).
    for row in rows[::10]:
        assert ng.load_mesh(folder / row["file"]).n_faces > 0


@pytest.mark.slow
def test_psb_dev_copy(tmp_path):
    source = shared_path("psb_segmentation_dev")
    shared_path("shrec07_watertight_dev")
    status = SCRIPTS["psb_segmentation"].main(
        ["--root", str(tmp_path), "--from", str(source), "--quiet"]
    )
    assert status == 0
    folder = tmp_path / "psb_segmentation"
    rows = labels_of(folder)
    assert len(rows) == 190
    classes = [c for c in SCRIPTS["shrec07_watertight"].CLASSES if c != "spring"]
    assert sorted({row["class_name"] for row in rows}) == sorted(classes)
    assert all(sum(r["class_name"] == c for r in rows) == 10 for c in classes)
    for row in rows:
        segs = list((folder / "segmentations" / row["model_id"]).glob("*.seg.gz"))
        assert len(segs) == int(row["n_segmentations"]) >= 1
    for row in rows[::10]:  # one per class: labels = faces of the mesh as the loader reads it
        mesh = ng.load_mesh(folder / row["file"])
        seg = folder / "segmentations" / row["model_id"] / f"{row['model_id']}_0.seg.gz"
        labels = np.array(gzip.decompress(seg.read_bytes()).split(), dtype=np.int64)
        assert labels.shape == (mesh.n_faces,)
