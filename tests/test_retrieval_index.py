"""The retrieval index: what it stores, incremental and resumed runs, concurrent writers, and
hostile database files."""

from __future__ import annotations

import csv
import dataclasses
import gzip
import hashlib
import json
import os
import pickle
import random
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import nodalgraph as ng
import retrieval
from tests.conftest import index_content

#: Small parameters, so that a model takes a fraction of a second.
KINDS = {"shape_dna": {"n_eigenvalues": 10}, "nodal_graph": {"k": 20, "bands": 4}}
REPOSITORY = Path(retrieval.__file__).resolve().parents[1]


def copy_collection(collection: Path, target: Path) -> Path:
    shutil.copytree(collection.parent, target)
    return target / collection.name


def csv_rows(labels: Path) -> list[dict]:
    with labels.open(newline="") as handle:
        return list(csv.DictReader(handle))


# ----------------------------------------------------------------------------------------------
# What an index holds


def test_index_of_a_csv_holds_the_models_and_their_exact_descriptors(small_collection, tmp_path):
    summary = retrieval.build_index(small_collection, tmp_path / "index.sqlite", KINDS)
    rows = csv_rows(small_collection)
    assert (summary.models, summary.computed, summary.skipped, summary.failed) == (6, 6, 0, 0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        summary.computed = 0
    with retrieval.Index(tmp_path / "index.sqlite") as index:
        models = index.models()
        assert [model.path for model in models] == [row["file"] for row in rows]
        assert index.labels() == tuple(row["class_name"] for row in rows)
        assert [dict(model.metadata) for model in models] == [
            {"model_id": row["model_id"]} for row in rows
        ]
        for model in models:
            file = small_collection.parent / model.path
            assert model.file == file.resolve()
            assert model.sha256 == hashlib.sha256(file.read_bytes()).hexdigest()
            mesh = ng.load_mesh(file)
            assert (model.n_vertices, model.n_faces) == (mesh.n_vertices, mesh.n_faces)
        for kind, parameters in KINDS.items():
            ids, descriptors = index.descriptors(kind)
            assert list(ids) == [model.id for model in models]
            assert not ids.flags.writeable
            for model, stored in zip(models, descriptors, strict=True):
                expected = ng.describe(ng.load_mesh(model.file), kind, **parameters)
                assert stored.kind == kind
                assert dict(stored.parameters) == dict(expected.parameters)
                assert stored.arrays.keys() == expected.arrays.keys()
                for name, array in expected.arrays.items():
                    # float64 blobs: the stored numbers are the computed ones, to the bit.
                    assert np.array_equal(stored.arrays[name], array)
                assert ng.descriptor_distance(stored, expected) == 0.0
            name = "values" if kind == "shape_dna" else "bands"
            matrix_ids, matrix = index.matrix(kind, name)
            assert np.array_equal(matrix_ids, ids) and not matrix.flags.writeable
            assert np.array_equal(matrix, [d.arrays[name].ravel() for d in descriptors])
        described = index.describe(models[1].file)
        for kind in KINDS:
            ids, descriptors = index.descriptors(kind)
            assert ng.descriptor_distance(described[kind], descriptors[1]) == 0.0
        info = index.info()
        assert info.n_models == 6 and dict(info.classes) == {
            "capsule": 2,
            "ellipsoid": 2,
            "torus": 2,
        }
        assert [item.kind for item in info.parameter_sets] == list(KINDS)
        assert all(item.n_descriptors == 6 and item.active for item in info.parameter_sets)
        assert index.failures() == ()
        assert "shape_dna" in info.format()


def test_default_kinds_share_one_spectrum_as_fusion_members(small_collection, tmp_path):
    """Kinds asked with their defaults are the members of one fusion of the same mesh."""
    retrieval.build_index(small_collection, tmp_path / "index.sqlite", ("shape_dna", "hks"))
    with retrieval.Index(tmp_path / "index.sqlite") as index:
        model = index.models()[0]
        fusion = ng.describe(ng.load_mesh(model.file), "fusion", kinds=("shape_dna", "hks"))
        described = index.describe(ng.load_mesh(model.file))
        for member in fusion.members:
            ids, descriptors = index.descriptors(member.kind)
            assert ids[0] == model.id
            assert ng.descriptor_distance(descriptors[0], member) == 0.0
            for name, array in member.arrays.items():
                assert np.array_equal(described[member.kind].arrays[name], array)


def test_a_member_failing_on_a_small_mesh_does_not_fail_the_others(tmp_path):
    """shape_dna (50 eigenvalues) fits an 81-vertex mesh, hks (100) does not: grouped into one
    fusion they would fail together; each kind is then described on its own."""
    folder = tmp_path / "small"
    folder.mkdir()
    small = ng.simplify(ng.icosphere(2), 80)
    small.to_trimesh().export(folder / "small.off", file_type="off")
    summary = retrieval.build_index(folder, tmp_path / "index.sqlite", ("shape_dna", "hks"))
    assert summary.failed == 1
    assert [(f.kind, f.error) for f in summary.failures] == [("hks", "SolverError")]
    with retrieval.Index(tmp_path / "index.sqlite") as index:
        _, descriptors = index.descriptors("shape_dna")
        expected = ng.describe(ng.load_mesh(folder / "small.off"), "shape_dna")
        assert ng.descriptor_distance(descriptors[0], expected) == 0.0
        assert len(index.descriptors("hks")[1]) == 0


def test_max_vertices_simplifies_before_describing(small_collection, tmp_path):
    summary = retrieval.build_index(
        small_collection,
        tmp_path / "index.sqlite",
        {"shape_dna": {"n_eigenvalues": 10}},
        max_vertices=300,
    )
    assert summary.computed == 6
    with retrieval.Index(tmp_path / "index.sqlite") as index:
        model = index.models()[0]
        mesh = ng.load_mesh(model.file)
        assert model.n_vertices == mesh.n_vertices > 300
        _, descriptors = index.descriptors("shape_dna", {"max_vertices": 300})
        expected = ng.describe(mesh, "shape_dna", n_eigenvalues=10, max_vertices=300)
        assert descriptors[0].parameters["max_vertices"] == 300
        assert ng.descriptor_distance(descriptors[0], expected) == 0.0


def test_a_folder_is_searched_recursively_and_a_broken_mesh_is_a_failure(
    small_collection, tmp_path
):
    folder = tmp_path / "folder"
    (folder / "sub" / "deeper").mkdir(parents=True)
    files = sorted((small_collection.parent / "meshes").iterdir())
    shutil.copy(files[0], folder / "a.off")
    with gzip.open(folder / "sub" / "b.OFF.gz", "wb") as handle:
        handle.write(files[1].read_bytes())
    (folder / "sub" / "deeper" / "broken.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    (folder / "notes.txt").write_text("not a mesh")
    summary = retrieval.build_index(folder, tmp_path / "index.sqlite", KINDS)
    assert (summary.models, summary.computed, summary.failed) == (3, 2, 1)
    assert {failure.path for failure in summary.failures} == {"sub/deeper/broken.off"}
    with retrieval.Index(tmp_path / "index.sqlite") as index:
        models = {model.path: model for model in index.models()}
        assert set(models) == {"a.off", "sub/b.OFF.gz", "sub/deeper/broken.off"}
        assert index.labels() == (None, None, None)
        broken = models["sub/deeper/broken.off"]
        assert broken.n_vertices is None
        failures = index.failures()
        assert {(f.model_id, f.kind, f.error) for f in failures} == {
            (broken.id, kind, "MeshError") for kind in KINDS
        }
        assert all("broken.off" in failure.message for failure in failures)
        for kind in KINDS:
            ids, _ = index.descriptors(kind)
            assert set(ids) == {models["a.off"].id, models["sub/b.OFF.gz"].id}
    # The failure is kept on a re-run (same bytes, same parameters), retried on demand.
    assert retrieval.build_index(folder, tmp_path / "index.sqlite", KINDS).skipped == 3
    again = retrieval.build_index(folder, tmp_path / "index.sqlite", KINDS, retry_failures=True)
    assert (again.failed, again.skipped) == (1, 2)


# ----------------------------------------------------------------------------------------------
# Incremental runs


def test_unchanged_files_are_skipped_changed_ones_and_new_parameters_recomputed(
    small_collection, tmp_path
):
    labels = copy_collection(small_collection, tmp_path / "data")
    path = tmp_path / "index.sqlite"
    retrieval.build_index(labels, path, KINDS)
    before = index_content(path)
    again = retrieval.build_index(labels, path, KINDS)
    assert (again.computed, again.skipped, again.removed) == (0, 6, 0)
    assert index_content(path) == before

    # Descriptors made by another nodalgraph version are made again.
    connection = sqlite3.connect(path)
    connection.execute("UPDATE descriptors SET version = '0.0.1' WHERE rowid % 2 = 0")
    connection.commit()
    connection.close()
    assert retrieval.build_index(labels, path, KINDS).computed > 0
    assert index_content(path) == before

    changed = labels.parent / csv_rows(labels)[2]["file"]
    ng.icosphere(2).to_trimesh().export(changed, file_type="off")
    third = retrieval.build_index(labels, path, KINDS)
    assert (third.computed, third.skipped) == (1, 5)
    with retrieval.Index(path) as index:
        model = index.models()[2]
        assert model.sha256 == hashlib.sha256(changed.read_bytes()).hexdigest()
        assert model.n_vertices == ng.icosphere(2).n_vertices
        ids, descriptors = index.descriptors("shape_dna")
        expected = ng.describe(ng.load_mesh(changed), "shape_dna", n_eigenvalues=10)
        assert ng.descriptor_distance(descriptors[list(ids).index(model.id)], expected) == 0.0
        # The old content's descriptors are gone: one per model and set.
        assert len(index_content(path)["descriptors"]) == 12

    fourth = retrieval.build_index(labels, path, {"shape_dna": {"n_eigenvalues": 12}})
    assert fourth.computed == 6
    with retrieval.Index(path) as index:
        _, latest = index.descriptors("shape_dna")
        assert {d.parameters["n_eigenvalues"] for d in latest} == {12}
        _, older = index.descriptors("shape_dna", {"n_eigenvalues": 10})
        assert {d.parameters["n_eigenvalues"] for d in older} == {10}
        with pytest.raises(retrieval.RetrievalError, match="2 'shape_dna' parameter sets match"):
            index.descriptors("shape_dna", {"operator": "fem_linear"})
        assert [item.active for item in index.parameter_sets()] == [False, False, True]

    rows = csv_rows(labels)
    with labels.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows[1:])
    fifth = retrieval.build_index(labels, path, KINDS)
    assert (fifth.models, fifth.removed, fifth.skipped) == (5, 1, 5)
    with retrieval.Index(path) as index:
        assert [model.path for model in index.models()] == [row["file"] for row in rows[1:]]


def test_progress_bar_on_request(small_collection, tmp_path, capsys):
    retrieval.build_index(small_collection, tmp_path / "index.sqlite", KINDS, progress=True)
    assert "6/6" in capsys.readouterr().err
    retrieval.build_index(small_collection, tmp_path / "index.sqlite", KINDS, progress=False)
    assert capsys.readouterr().err == ""


# ----------------------------------------------------------------------------------------------
# Killed, resumed, concurrent (each process a real `build_index` in a subprocess)

BUILD_SCRIPT = """
import json, sys
import retrieval
if __name__ == "__main__":  # the spawned workers import this file
    source, path, kinds, jobs = sys.argv[1:5]
    print(retrieval.build_index(source, path, json.loads(kinds), jobs=int(jobs), progress=False))
"""


def start_build(tmp_path: Path, labels: Path, path: Path, jobs: int = 1) -> subprocess.Popen:
    script = tmp_path / "build.py"
    script.write_text(BUILD_SCRIPT)
    environment = {**os.environ, "PYTHONPATH": str(REPOSITORY)}
    return subprocess.Popen(
        [sys.executable, str(script), str(labels), str(path), json.dumps(KINDS), str(jobs)],
        env=environment,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # A process started from a background job or a pytest-xdist worker inherits SIGINT
        # ignored; the build must get it as from a terminal, Ctrl-C.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


def count_rows(path: Path, table: str) -> int:
    """Rows of `table` committed so far (0 before the file or the table exists)."""
    if not path.exists():
        return 0
    try:
        # Not read-only: after a kill -9 the first reader recovers the WAL, which needs writing.
        connection = sqlite3.connect(path, timeout=10)
        try:
            return connection.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0]
        finally:
            connection.close()
    except sqlite3.OperationalError as error:
        if "no such table" in str(error):
            return 0
        raise


def committed(path: Path) -> int:
    """Descriptor rows committed so far."""
    return count_rows(path, "descriptors")


def registered(path: Path) -> int:
    """Model rows committed so far."""
    return count_rows(path, "models")


@pytest.mark.slow
def test_killed_runs_resume_to_the_same_database(tmp_path):
    # Sixteen models: enough commits that at least five kills land mid-run even when this
    # process is descheduled for a while (a loaded machine, the suite on every core) and the
    # build commits several models before the kill arrives.
    meshes = ng.synthetic_collection(
        4, classes=["torus", "ellipsoid", "capsule", "blob"], resolution=500
    )
    labels = ng.write_collection(meshes, tmp_path / "data")
    reference = tmp_path / "reference.sqlite"
    retrieval.build_index(labels, reference, KINDS)
    total = len(index_content(reference)["descriptors"])
    path = tmp_path / "index.sqlite"
    rng = random.Random(0)
    kills = []
    for round_number in range(24):
        start = committed(path)
        # Six kills: the three special rounds below and three plain ones; later rounds would
        # only repeat a SIGKILL after a commit, and the last build resumes whatever is left.
        if start == total or len(kills) == 6:
            break
        # The first round dies while registering the models, the others just after a model's
        # commit, while the next one is being described or written.
        # Once with two worker processes: they must exit with their killed parent (or they
        # would hold its pipes open, and communicate below would time out).
        process = start_build(tmp_path, labels, path, jobs=2 if round_number == 4 else 1)
        while process.poll() is None and (
            not path.exists() if round_number == 0 else committed(path) <= start
        ):
            time.sleep(0.005)
        time.sleep(rng.uniform(0.0, 0.1))
        if process.poll() is None:
            # SIGKILL: no cleanup at all; once SIGINT, as Ctrl-C.
            process.send_signal(signal.SIGINT if round_number == 2 else signal.SIGKILL)
            kills.append(committed(path))
        process.communicate(timeout=60)
        assert registered(path) in (0, len(meshes.meshes))
    assert len(kills) >= 5 and any(0 < done < total for done in kills), kills
    process = start_build(tmp_path, labels, path)
    _, errors = process.communicate(timeout=120)
    assert process.returncode == 0, errors
    connection = sqlite3.connect(path)
    assert connection.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    connection.close()
    assert index_content(path) == index_content(reference)


@pytest.mark.slow
def test_two_concurrent_writers_leave_one_sound_index(small_collection, tmp_path):
    reference = tmp_path / "reference.sqlite"
    retrieval.build_index(small_collection, reference, KINDS)
    path = tmp_path / "index.sqlite"
    processes = [start_build(tmp_path, small_collection, path, jobs) for jobs in (1, 2)]
    for process in processes:
        _, errors = process.communicate(timeout=180)
        assert process.returncode == 0, errors
    connection = sqlite3.connect(path)
    assert connection.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    paths = [row[0] for row in connection.execute("SELECT path FROM models")]
    connection.close()
    assert sorted(paths) == sorted(row["file"] for row in csv_rows(small_collection))
    assert index_content(path) == index_content(reference)


def test_a_writer_locked_out_too_long_gets_a_clear_error(small_collection, tmp_path):
    path = tmp_path / "index.sqlite"
    retrieval.build_index(small_collection, path, KINDS)
    before = index_content(path)
    other = sqlite3.connect(path, isolation_level=None)
    other.execute("BEGIN IMMEDIATE")  # another writer holds the lock
    try:
        with pytest.raises(retrieval.RetrievalError, match="locked by another process"):
            retrieval.build_index(small_collection, path, {"shape_dna": {}}, timeout=0.2)
        with retrieval.Index(path) as index:  # readers are not blocked (WAL)
            assert len(index.descriptors("shape_dna")[1]) == 6
    finally:
        other.execute("ROLLBACK")
        other.close()
    assert index_content(path) == before


# ----------------------------------------------------------------------------------------------
# Hostile and foreign files


def hostile_files(tmp_path: Path, collection: Path) -> dict:
    """Files that are not nodalgraph indexes of this schema, by what is wrong with them."""
    made = {}
    made["random bytes"] = tmp_path / "random.sqlite"
    made["random bytes"].write_bytes(np.random.default_rng(0).bytes(8192))
    made["another application"] = tmp_path / "other.sqlite"
    other = sqlite3.connect(made["another application"])
    other.execute("CREATE TABLE users (name TEXT)")
    other.commit()
    other.close()
    good = tmp_path / "good.sqlite"
    retrieval.build_index(collection, good, KINDS)
    for name, statement in (
        ("wrong schema version", "PRAGMA user_version = 99"),
        (
            "a trigger",
            "CREATE TRIGGER t AFTER INSERT ON models BEGIN DELETE FROM descriptors; END",
        ),
        ("a view", "CREATE VIEW v AS SELECT * FROM models"),
        ("another column", "ALTER TABLE models ADD COLUMN extra TEXT"),
    ):
        made[name] = tmp_path / f"{name.replace(' ', '_')}.sqlite"
        shutil.copy(good, made[name])
        connection = sqlite3.connect(made[name])
        connection.execute(statement)
        connection.commit()
        connection.close()
    made["truncated file"] = tmp_path / "truncated.sqlite"
    data = good.read_bytes()
    made["truncated file"].write_bytes(data[: len(data) // 3])
    return made


def test_hostile_database_files_are_refused_and_left_untouched(small_collection, tmp_path):
    for what, path in hostile_files(tmp_path, small_collection).items():
        before = path.read_bytes()
        with pytest.raises(retrieval.RetrievalError, match=str(path)) as raised:
            with retrieval.Index(path) as index:
                index.descriptors("shape_dna")
        with pytest.raises(retrieval.RetrievalError, match=str(path)):
            retrieval.build_index(small_collection, path, KINDS)
        assert path.read_bytes() == before, what
        assert isinstance(raised.value, ng.NodalGraphError)


def test_hostile_rows_give_a_clear_error_and_nothing_is_unpickled(small_collection, tmp_path):
    path = tmp_path / "index.sqlite"
    retrieval.build_index(small_collection, path, KINDS)
    marker = tmp_path / "executed"

    class Payload:
        def __reduce__(self):
            return (Path.touch, (marker,))

    cases = {
        "truncated blob": "UPDATE descriptors SET data = substr(data, 1, 20)",
        "odd-sized blob": "UPDATE descriptors SET data = substr(data, 1, 21)",
        "pickle in the blob": ("UPDATE descriptors SET data = ?", (pickle.dumps(Payload()),)),
        "pickle as header": ("UPDATE descriptors SET header = ?", (pickle.dumps(Payload()),)),
        "header not a descriptor": "UPDATE descriptors SET header = '{\"arrays\": 3}'",
        "text as blob": "UPDATE descriptors SET data = 'abcdefgh'",
        "metadata not JSON": "UPDATE models SET metadata = 'DROP TABLE models'",
        "NaN in the last model's blob": (
            "UPDATE descriptors SET data = ? || substr(data, 9) WHERE sha256 = "
            "(SELECT sha256 FROM models ORDER BY id DESC LIMIT 1)",
            (np.array([np.nan]).tobytes(),),
        ),
    }
    for what, statement in cases.items():
        copy = tmp_path / f"{what.replace(' ', '_')}.sqlite"
        shutil.copy(path, copy)
        connection = sqlite3.connect(copy)
        sql, arguments = statement if isinstance(statement, tuple) else (statement, ())
        connection.execute(sql, arguments)
        connection.commit()
        connection.close()
        with retrieval.Index(copy) as index:
            with pytest.raises(retrieval.RetrievalError, match=str(copy)):
                index.models()
                index.descriptors("shape_dna")
            with pytest.raises(retrieval.RetrievalError, match=str(copy)):
                index.models()
                index.matrix("shape_dna", "values")
    assert not marker.exists()


def test_sql_in_paths_and_labels_is_data(small_collection, tmp_path):
    folder = tmp_path / "data"
    folder.mkdir()
    names = ["x'); DROP TABLE models; --.off", 'y"; DELETE FROM descriptors; --.off']
    labels = ["a' OR '1'='1", "b'); DROP TABLE parameter_sets; --"]
    files = sorted((small_collection.parent / "meshes").iterdir())
    for name, file in zip(names, files, strict=False):
        shutil.copy(file, folder / name)
    with (folder / "labels.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(("file", "class_name", "note"))
        writer.writerows(zip(names, labels, ["--", "'; SELECT 1; --"], strict=True))
    path = tmp_path / "index.sqlite"
    summary = retrieval.build_index(folder / "labels.csv", path, KINDS)
    assert summary.computed == 2
    with retrieval.Index(path) as index:
        assert [model.path for model in index.models()] == names
        assert index.labels() == tuple(labels)
        assert index.models()[1].metadata["note"] == "'; SELECT 1; --"
        assert len(index.descriptors("nodal_graph")[1]) == 2
        assert len(index.parameter_sets()) == 2


# ----------------------------------------------------------------------------------------------
# Bad arguments


def test_bad_arguments_raise_one_retrieval_error(small_collection, tmp_path):
    path = tmp_path / "index.sqlite"
    bad_csv = tmp_path / "bad.csv"
    bad_csv.write_text("path,label\na.off,x\n")
    missing_csv = tmp_path / "missing.csv"
    missing_csv.write_text("file,class_name\nnowhere.off,x\n")
    cases = [
        (lambda: retrieval.build_index(tmp_path / "nothing", path, KINDS), "neither a folder"),
        (lambda: retrieval.build_index(bad_csv, path, KINDS), "file, class_name"),
        (lambda: retrieval.build_index(missing_csv, path, KINDS), "nowhere.off"),
        (lambda: retrieval.build_index(small_collection, path, ("spectra",)), "unknown descriptor"),
        (lambda: retrieval.build_index(small_collection, path, ()), "at least one"),
        (lambda: retrieval.build_index(small_collection, path, {"hks": 3}), "must be a mapping"),
        (lambda: retrieval.build_index(small_collection, path, KINDS, jobs=0), "jobs"),
        (
            lambda: retrieval.build_index(small_collection, path, KINDS, jobs=10**20),
            "jobs: .* 1024",
        ),
        (
            lambda: retrieval.build_index(small_collection, path, KINDS, max_vertices=-1),
            "max_vertices",
        ),
        (lambda: retrieval.build_index(small_collection, path, KINDS, prune="no"), "prune"),
        (lambda: retrieval.build_index(small_collection, path, KINDS, progress=1), "progress"),
        (
            lambda: retrieval.build_index(small_collection, path, KINDS, timeout=float("nan")),
            "timeout",
        ),
        (lambda: retrieval.Index(tmp_path / "absent.sqlite"), "does not exist"),
        (lambda: retrieval.Index(tmp_path), "not a file"),
    ]
    for call, message in cases:
        with pytest.raises(retrieval.RetrievalError, match=message):
            call()
    assert not path.exists()
    for kinds, message in (
        ({"shape_dna": {"n_eigenvalues": -1}}, "n_eigenvalues"),
        ({"hks": {"times": 3}}, "unknown parameter"),
        ({"wks": {"operator": "nope"}}, "operator"),
        ({"fusion": {"kinds": ["hks", "nope"]}}, "kinds"),
    ):
        with pytest.raises(retrieval.RetrievalError, match=message):
            retrieval.build_index(small_collection, path, kinds)
    assert not path.exists()
    retrieval.build_index(small_collection, path, KINDS)
    with retrieval.Index(path) as index:
        with pytest.raises(retrieval.RetrievalError, match="no 'hks' descriptors"):
            index.descriptors("hks")
        with pytest.raises(retrieval.RetrievalError, match="unknown descriptor kind"):
            index.descriptors("spectra")
        with pytest.raises(retrieval.RetrievalError, match="no model of id 99"):
            index.model(99)
        with pytest.raises(retrieval.RetrievalError, match="no model of id 2361183241434822606848"):
            index.model(2**71)
        with pytest.raises(retrieval.RetrievalError, match="no models of ids"):
            index.labels([1, 99])
        with pytest.raises(retrieval.RetrievalError, match="sequence of model ids"):
            index.labels("1")
        with pytest.raises(retrieval.RetrievalError, match="int model ids"):
            index.labels([1.0])
        with pytest.raises(retrieval.RetrievalError, match="mesh: .*nowhere.off"):
            index.describe(tmp_path / "nowhere.off")
        with pytest.raises(retrieval.RetrievalError, match="cannot describe it with 'nodal_graph'"):
            index.describe(ng.icosphere(0))  # 12 vertices: fewer than k = 20 eigenpairs
        with pytest.raises(retrieval.RetrievalError, match="no array 'bands'"):
            index.matrix("shape_dna", "bands")
        with pytest.raises(retrieval.RetrievalError, match="0 'shape_dna' parameter sets"):
            index.descriptors("shape_dna", {"n_eigenvalues": 11})
