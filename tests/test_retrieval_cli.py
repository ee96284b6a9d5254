"""``nodalgraph-retrieval``: each subcommand against the library it calls, the exit convention of
`nodalgraph.cli` (0 done, 1 models that could not be described, 2 and one line for a bad
argument or input, 130 on Ctrl-C), and the demo's folder written whole or not at all."""

from __future__ import annotations

import csv
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import nodalgraph as ng
import retrieval
import retrieval.cli
from retrieval.cli import PROG, main

REPOSITORY = Path(retrieval.__file__).resolve().parents[1]

#: Two kinds that share one spectrum of the small meshes below (a fraction of a second each).
KINDS = ("shape_dna", "hks")

#: Two classes of three, far apart for Shape-DNA: near-spheres and ellipsoids 2.5 times longer.
AXES = {
    "round": [(1.0, 1.0, 1.0), (1.1, 1.0, 0.95), (1.0, 1.05, 1.1)],
    "long": [(1.0, 1.0, 2.5), (1.0, 1.1, 2.8), (0.9, 1.0, 2.4)],
}


def _write_collection(folder: Path) -> Path:
    """The meshes of `AXES` in the data sets' layout; returns the labels.csv."""
    (folder / "meshes").mkdir(parents=True)
    sphere = ng.icosphere(2)
    rows = []
    for label, axes in AXES.items():
        for i, scale in enumerate(axes):
            name = f"meshes/{label}_{i}.off"
            ng.Mesh(sphere.vertices * scale, sphere.faces).to_trimesh().export(folder / name)
            rows.append((name, label))
    return _write_labels(folder / "labels.csv", rows)


def _write_labels(path: Path, rows, header=("file", "class_name")) -> Path:
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)
    return path


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> tuple[Path, Path, str]:
    """(labels.csv, index file, stdout of the ``index`` command that built it)."""
    folder = tmp_path_factory.mktemp("cli")
    labels = _write_collection(folder / "collection")
    index = folder / "index.sqlite"
    capture = _Capture()
    with capture:
        status = main(["index", str(labels), str(index), "--kinds", *KINDS, "--no-progress"])
    assert status == 0, capture.err
    return labels, index, capture.out


class _Capture:
    """Standard output and error of a block (the module fixture cannot use capsys)."""

    def __enter__(self):
        import io

        self._saved = sys.stdout, sys.stderr
        sys.stdout, sys.stderr = io.StringIO(), io.StringIO()
        return self

    def __exit__(self, *exc):
        self.out, self.err = sys.stdout.getvalue(), sys.stderr.getvalue()
        sys.stdout, sys.stderr = self._saved


def _one_error_line(capsys, *fragments: str) -> str:
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"{PROG}: error: "), err
    for fragment in fragments:
        assert fragment in lines[0], err
    return lines[0]


def _expected_evaluation(index_path: Path, kinds, labels=None) -> retrieval.Evaluation:
    """The evaluation the library gives for every model of the index."""
    with retrieval.Index(index_path) as index:
        distances = {}
        for kind in kinds:
            ids, descriptors = index.descriptors(kind)
            distances[kind] = ng.descriptor_distances(descriptors)
        return retrieval.evaluate(distances, index.labels(ids) if labels is None else labels)


def _tree(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


# ----------------------------------------------------------------------------------------------
# index and info


def test_index_prints_the_summary_and_stores_what_build_index_stores(built, tmp_path):
    labels, index, out = built
    assert out.startswith(f"{index}: 6 models, 6 computed, 0 skipped, 0 failed, 0 removed in ")
    assert len(out.splitlines()) == 1
    with retrieval.Index(index) as opened:
        sets = opened.parameter_sets()
        assert [item.kind for item in sets] == list(KINDS)
        # The default --max-vertices is describe's.
        assert all(item.requested["max_vertices"] == 5000 for item in sets)
        assert opened.labels() == ("round",) * 3 + ("long",) * 3
        stored = {kind: opened.descriptors(kind)[1] for kind in KINDS}
    direct = tmp_path / "direct.sqlite"
    retrieval.build_index(labels, direct, KINDS)
    with retrieval.Index(direct) as opened:
        for kind in KINDS:
            for a, b in zip(stored[kind], opened.descriptors(kind)[1], strict=True):
                assert a.to_dict() == b.to_dict()


def test_index_options_reach_build_index(built, tmp_path, capsys):
    labels, index, _ = built
    copy = tmp_path / "copy.sqlite"
    shutil.copy(index, copy)
    assert main(["index", str(labels), str(copy), "--kinds", *KINDS]) == 0
    assert ", 0 computed, 6 skipped, 0 failed" in capsys.readouterr().out
    argv = ["index", str(labels), str(copy), "--kinds", "shape_dna", "--max-vertices", "none"]
    assert main([*argv, "--jobs", "1", "--timeout", "5"]) == 0
    assert ", 6 computed, 0 skipped" in capsys.readouterr().out
    with retrieval.Index(copy) as opened:
        active = [item for item in opened.parameter_sets() if item.active]
        assert [(item.kind, item.requested["max_vertices"]) for item in active] == [
            ("shape_dna", None)
        ]
    # --keep-missing keeps the models the source no longer lists; the default drops them.
    fewer = _write_labels(labels.parent / "fewer.csv", list(csv.reader(labels.open()))[1:3])
    assert main(["index", str(fewer), str(copy), "--kinds", "shape_dna", "--keep-missing"]) == 0
    assert ", 0 removed" in capsys.readouterr().out
    assert main(["index", str(fewer), str(copy), "--kinds", "shape_dna"]) == 0
    assert ", 4 removed" in capsys.readouterr().out
    fewer.unlink()


def test_a_broken_mesh_is_listed_the_run_goes_on_and_exits_1(built, tmp_path, capsys):
    labels, _, _ = built
    folder = tmp_path / "folder"
    shutil.copytree(labels.parent / "meshes", folder)
    (folder / "broken.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    index = tmp_path / "index.sqlite"
    assert main(["index", str(folder), str(index), "--kinds", "shape_dna"]) == 1
    captured = capsys.readouterr()
    assert ": 7 models, 6 computed, 0 skipped, 1 failed" in captured.out
    assert "  failed: broken.off (shape_dna): MeshError: " in captured.out
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{PROG}: error: 1 of 7 models"), captured.err
    assert "broken.off" in lines[0] and str(index) in lines[0]
    # The failure is kept: a rerun says so and exits 1 again; the index is complete otherwise.
    assert main(["index", str(folder), str(index), "--kinds", "shape_dna"]) == 1
    captured = capsys.readouterr()
    assert ", 7 skipped, 0 failed" in captured.out
    assert "1 models keep the failures of an earlier run" in captured.out
    with retrieval.Index(index) as opened:
        assert len(opened.descriptors("shape_dna")[0]) == 6
    # An index of a folder has no labels: evaluate says where to give them, in one line.
    assert main(["evaluate", str(index)]) == 2
    _one_error_line(capsys, "0 models have a label", "give them with --labels CSV")
    # Once the file is gone, the index is whole again: exit 0.
    (folder / "broken.off").unlink()
    assert main(["index", str(folder), str(index), "--kinds", "shape_dna"]) == 0


def test_info_prints_index_info_as_text_and_json(built, capsys):
    _, index, _ = built
    assert main(["info", str(index)]) == 0
    with retrieval.Index(index) as opened:
        info = opened.info()
    assert capsys.readouterr().out == info.format() + "\n"
    assert main(["info", str(index), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data == info.to_dict()
    assert data["n_models"] == 6 and data["classes"] == {"long": 3, "round": 3}
    assert [item["kind"] for item in data["parameter_sets"]] == list(KINDS)
    assert all(item["n_descriptors"] == 6 for item in data["parameter_sets"])


@pytest.mark.slow
def test_index_on_a_dask_cluster_stores_what_a_local_run_stores(built, tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    labels, index, _ = built
    path = tmp_path / "cluster.sqlite"
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, protocol="tcp", dashboard_address=":0"
    ) as cluster:
        argv = ["index", str(labels), str(path), "--kinds", *KINDS, "--no-progress"]
        assert main([*argv, "--scheduler", cluster.scheduler_address]) == 0
    assert ": 6 models, 6 computed, 0 skipped, 0 failed" in capsys.readouterr().out
    with retrieval.Index(index) as local, retrieval.Index(path) as remote:
        for kind in KINDS:
            ids, made_here = local.descriptors(kind)
            remote_ids, made_there = remote.descriptors(kind)
            assert np.array_equal(ids, remote_ids)
            assert [d.to_dict() for d in made_here] == [d.to_dict() for d in made_there]


# ----------------------------------------------------------------------------------------------
# query


def test_query_by_model_id_prints_the_library_result(built, capsys):
    _, index, _ = built
    assert main(["query", str(index), "--id", "2", "--kind", "shape_dna", "-k", "3"]) == 0
    expected = retrieval.query(index, 2, kind="shape_dna", k=3)
    assert capsys.readouterr().out == expected.format_table()
    # Model 2 is round: its two classmates come first, itself left out.
    assert [hit.label for hit in expected.hits] == ["round", "round", "long"]
    assert 2 not in expected.model_ids


def test_query_by_a_mesh_file_of_the_index_finds_it_at_distance_zero(built, capsys):
    labels, index, _ = built
    mesh = labels.parent / "meshes" / "long_1.off"
    assert main(["query", str(index), str(mesh), "--kind", "hks", "-k", "2", "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data == json.loads(json.dumps(retrieval.query(index, mesh, kind="hks", k=2).to_dict()))
    # Described as the index described it: the stored numbers to the bit.
    assert data["hits"][0]["path"] == "meshes/long_1.off" and data["hits"][0]["distance"] == 0.0


def test_query_with_a_fusion_made_now_and_a_json_file(built, tmp_path, capsys):
    _, index, _ = built
    out = tmp_path / "q.json"
    argv = ["query", str(index), "--id", "4", "--fuse", "shape_dna=1", "hks=2.5"]
    assert main([*argv, "--json", str(out)]) == 0
    expected = retrieval.query(index, 4, kind={"shape_dna": 1.0, "hks": 2.5})
    assert capsys.readouterr().out == expected.format_table() + f"wrote {out}\n"
    assert json.loads(out.read_text()) == json.loads(json.dumps(expected.to_dict()))
    assert len(expected.hits) == 5  # -k 10 in a collection of 6: every other model


def test_approximate_query_reranks_exactly(built, tmp_path, capsys):
    pytest.importorskip("faiss")
    _, index, _ = built
    copy = tmp_path / "index.sqlite"  # the approximate index is kept beside the file
    shutil.copy(index, copy)
    assert main(["query", str(copy), "--id", "1", "--kind", "shape_dna", "--approximate"]) == 0
    table = capsys.readouterr().out
    exact = retrieval.query(index, 1, kind="shape_dna")
    # The candidates cover this small collection: the exact hits and distances, marked.
    assert table == exact.format_table().replace("(exact)", "(approximate)", 1)


# ----------------------------------------------------------------------------------------------
# evaluate


def test_evaluate_prints_the_library_table_of_every_kind(built, capsys):
    _, index, _ = built
    assert main(["evaluate", str(index)]) == 0
    captured = capsys.readouterr()
    expected = _expected_evaluation(index, KINDS)
    assert captured.out == expected.format_table() and captured.err == ""
    # The classes are far apart for Shape-DNA: every first tier is perfect.
    assert expected.measures["shape_dna"].overall.first_tier == 1.0
    assert main(["evaluate", str(index), "--kinds", "hks", "hks"]) == 0
    assert capsys.readouterr().out == _expected_evaluation(index, ["hks"]).format_table()


def test_evaluate_writes_json_csv_plots_and_html(built, tmp_path, capsys):
    _, index, _ = built
    out = tmp_path / "out"
    argv = ["evaluate", str(index), "--json", str(out / "e.json"), "--csv", str(out / "e.csv")]
    argv += ["--plots", str(out / "plots"), "--html", str(out / "r.html"), "--top-k", "2"]
    assert main([*argv, "--kinds", "hks"]) == 0
    expected = _expected_evaluation(index, ["hks"])
    assert json.loads((out / "e.json").read_text()) == json.loads(json.dumps(expected.to_dict()))
    with (out / "e.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [(row["kind"], row["scope"], row["class"]) for row in rows] == [
        ("hks", "class", "long"),
        ("hks", "class", "round"),
        ("hks", "micro", ""),
        ("hks", "macro", ""),
    ]
    pictures = {"precision_recall.png", "distance_matrix_hks.png"}
    assert _tree(out / "plots") == pictures
    for name in pictures:
        assert (out / "plots" / name).read_bytes().startswith(b"\x89PNG")
    html = (out / "r.html").read_text()
    # Each of the 6 queries shows its 2 nearest models, as thumbnails: each model's embedded
    # once, beside the 2 plots.
    assert html.count("<img") >= 6 * (1 + 2)
    assert html.count("data:image/png;base64,") == 6 + 2
    assert "meshes/round_0.off" in html
    written = {line.removeprefix("wrote ") for line in capsys.readouterr().out.splitlines()}
    assert {str(out / name) for name in ("e.json", "e.csv", "r.html")} <= written
    assert {str(out / "plots" / name) for name in pictures} <= written


def test_labels_csv_overrides_the_index_labels(built, tmp_path, capsys):
    labels, index, _ = built
    rows = list(csv.reader(labels.open()))[1:]
    # One round and one long model per new class: Shape-DNA no longer finds its class first.
    mixed = [(name, "ab"[i % 2]) for i, (name, _) in enumerate(rows)]
    mixed[-1] = (mixed[-1][0], "")  # no label: left out, with a note
    override = _write_labels(labels.parent / "mixed.csv", mixed)
    try:
        assert (
            main(["evaluate", str(index), "--labels", str(override), "--kinds", "shape_dna"]) == 0
        )
    finally:
        override.unlink()
    captured = capsys.readouterr()
    with retrieval.Index(index) as opened:
        ids, descriptors = opened.descriptors("shape_dna")
    expected = retrieval.evaluate(
        {"shape_dna": ng.descriptor_distances(descriptors[:5])}, [label for _, label in mixed[:5]]
    )
    assert captured.out == expected.format_table()
    assert expected.measures["shape_dna"].overall.first_tier < 1.0
    assert captured.err == (
        f"{PROG}: note: 1 of 6 models have no label and are left out of the evaluation "
        f"(first: meshes/long_2.off)\n"
    )


@pytest.mark.parametrize(
    ("change", "fragment"),
    [
        ("drop the last row", "the index's model meshes/long_2.off ("),
        ("add a row", "line 8: meshes/extra.off is not a model of the index"),
        ("repeat a row", "line 8 lists meshes/round_0.off again (line 2)"),
        ("no class_name column", "needs the columns file and class_name; missing ['class_name']"),
    ],
)
def test_labels_that_do_not_match_the_index_are_one_line(built, capsys, change, fragment):
    labels, index, _ = built
    rows = list(csv.reader(labels.open()))[1:]
    header = ("file", "class_name")
    if change == "drop the last row":
        rows = rows[:-1]
    elif change == "add a row":
        rows.append(("meshes/extra.off", "round"))
    elif change == "repeat a row":
        rows.append(rows[0])
    else:
        header, rows = ("file", "label"), rows
    bad = _write_labels(labels.parent / "bad.csv", rows, header)
    try:
        assert main(["evaluate", str(index), "--labels", str(bad)]) == 2
    finally:
        bad.unlink()
    _one_error_line(capsys, f"argument --labels: {bad}", fragment)


def test_failed_and_unlabelled_models_are_left_out_with_a_note(built, tmp_path, capsys):
    labels, _, _ = built
    folder = tmp_path / "c"
    shutil.copytree(labels.parent, folder)
    (folder / "meshes" / "broken.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    rows = [*list(csv.reader((folder / "labels.csv").open()))[1:], ("meshes/broken.off", "long")]
    _write_labels(folder / "labels.csv", rows)
    index = tmp_path / "index.sqlite"
    assert main(["index", str(folder / "labels.csv"), str(index), "--kinds", *KINDS]) == 1
    capsys.readouterr()
    assert main(["evaluate", str(index)]) == 0
    captured = capsys.readouterr()
    assert captured.out == _expected_evaluation(index, KINDS).format_table()
    notes = captured.err.splitlines()
    assert len(notes) == len(KINDS)
    for kind, note in zip(KINDS, notes, strict=True):
        assert note.startswith(
            f"{PROG}: note: 1 of 7 models have no {kind!r} descriptor and are left out of the "
            "evaluation (first: meshes/broken.off: MeshError: "
        ), note


def test_html_needs_the_mesh_files(built, tmp_path, capsys):
    labels, _, _ = built
    folder = tmp_path / "c"
    shutil.copytree(labels.parent, folder)
    index = tmp_path / "index.sqlite"
    assert main(["index", str(folder / "labels.csv"), str(index), "--kinds", "shape_dna"]) == 0
    (folder / "meshes" / "long_1.off").unlink()
    capsys.readouterr()
    argv = ["evaluate", str(index), "--html", str(tmp_path / "r.html"), "--plots", "p"]
    assert main(argv) == 2
    _one_error_line(capsys, "argument --html", f"(first: {folder / 'meshes' / 'long_1.off'})")
    assert not (tmp_path / "r.html").exists() and not Path("p").exists()


# ----------------------------------------------------------------------------------------------
# Errors: one line, exit 2, nothing written


def _bad_cases(built, tmp_path: Path) -> list[tuple[list[str], str]]:
    labels, index, _ = built
    foreign = tmp_path / "foreign.sqlite"
    foreign.write_bytes(np.random.default_rng(0).bytes(4096))
    text = tmp_path / "notes.txt"
    text.write_text("not a mesh list")
    new = str(tmp_path / "new.sqlite")
    mesh = str(labels.parent / "meshes" / "round_0.off")
    listing_a_missing_file = _write_labels(tmp_path / "labels.csv", [("gone.off", "round")])
    return [
        ([], "the following arguments are required: COMMAND"),
        (["--bogus"], "unrecognized arguments: --bogus"),
        (["--bogus", "info", str(index)], "unrecognized arguments: --bogus"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
        (["index", str(tmp_path / "missing"), new], "'" + str(tmp_path / "missing") + "'"),
        (["index", str(text), new], "is neither a folder nor a .csv file"),
        (["index", str(listing_a_missing_file), new], "'gone.off' (line 2)"),
        (["index", str(labels), str(foreign)], str(foreign)),
        (["index", str(labels), new, "--kinds", "nope"], "argument --kinds: invalid choice"),
        (["index", str(labels), new, "--kinds"], "argument --kinds"),
        (["index", str(labels), new, "--jobs", "0"], "argument --jobs"),
        (["index", str(labels), new, "--max-vertices", "0"], "argument --max-vertices"),
        (["index", str(labels), new, "--max-vertices", "many"], "argument --max-vertices"),
        (["index", str(labels), new, "--timeout", "nan"], "argument --timeout"),
        (["index", str(labels), new, "--timeout", "-1"], "argument --timeout"),
        (["index", str(labels), new, "--scheduler", "nope://host:1"], "not a scheduler address"),
        (
            ["index", str(labels), new, "--scheduler", "tcp://127.0.0.1:1", "--jobs", "2"],
            "jobs: 2 with a scheduler",
        ),
        (["query", str(index)], "give either MESH_FILE or --id N"),
        (["query", str(index), mesh, "--id", "1"], "not both"),
        (["query", str(index), "--id", "1"], "holds no fusion, so name one of the kinds"),
        (["query", str(index), "--id", "99", "--kind", "hks"], "no model of id 99"),
        (["query", str(index), "--id", "-1"], "argument --id"),
        (["query", str(index), "--id", "1", "--kind", "wks"], "no 'wks' descriptors"),
        (["query", str(index), "--id", "1", "-k", "0"], "argument -k/--k"),
        (["query", str(index), "--id", "1", "--fuse", "hks"], "expected KIND=WEIGHT"),
        (["query", str(index), "--id", "1", "--fuse", "hks=0"], "the weight of hks"),
        (
            ["query", str(index), "--id", "1", "--fuse", "hks=5e-324", "shape_dna=1"],
            "argument --fuse: the weight of hks must be a finite number > 0 (a normal float",
        ),
        (["query", str(index), "--id", "1", "--fuse", "fusion=1"], "expected KIND=WEIGHT"),
        (["query", str(index), "--id", "1", "--fuse", "hks=1", "hks=2"], "repeated: hks"),
        (["query", str(index), "--id", "1", "--kind", "hks", "--fuse", "hks=1"], "not allowed"),
        (["query", str(index), "--id", "1", "--kind", "hks", "--json", "q.txt"], "argument --json"),
        (["query", str(index), str(text), "--kind", "hks"], str(text)),
        (["query", str(index), str(tmp_path / "m.off"), "--kind", "hks"], "m.off does not exist"),
        (["query", str(foreign), "--id", "1"], str(foreign)),
        (["info", str(tmp_path / "missing.sqlite")], "missing.sqlite does not exist"),
        (["info", str(tmp_path)], "is a folder, not a file"),
        (["info", str(foreign)], str(foreign)),
        (["evaluate", str(foreign)], str(foreign)),
        (["evaluate", str(index), "--kinds", "wks"], "holds no 'wks' descriptors"),
        (["evaluate", str(index), "--labels", str(tmp_path / "l.csv")], "l.csv does not exist"),
        (["evaluate", str(index), "--json", str(tmp_path / "e.txt")], "argument --json"),
        (["evaluate", str(index), "--csv", str(tmp_path)], "argument --csv"),
        (["evaluate", str(index), "--html", str(text / "r.html")], "argument --html"),
        (["evaluate", str(index), "--plots", str(text)], "argument --plots"),
        (["evaluate", str(index), "--top-k", "0"], "argument --top-k"),
        (["evaluate", str(index), "--html", str(tmp_path / "r.html"), "--top-k", "6"], "--top-k 5"),
        (["demo", "--per-class", "1"], "argument --per-class"),
        (["demo", "--classes", "teapot"], "argument --classes: invalid choice: 'teapot'"),
        (["demo", "--out", ""], "argument --out"),
        (["demo", "--jobs", "two"], "argument --jobs"),
    ]


def test_bad_arguments_and_inputs_are_one_line_exit_2_and_write_nothing(
    built, tmp_path, monkeypatch, capsys
):
    inputs = tmp_path / "inputs"
    inputs.mkdir()
    cases = _bad_cases(built, inputs)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    before = _tree(inputs), built[1].read_bytes()
    for argv, fragment in cases:
        assert main(argv) == 2, argv
        _one_error_line(capsys, fragment)
        assert _tree(work) == set(), argv
    assert (_tree(inputs), built[1].read_bytes()) == before


def test_the_arguments_several_commands_take_read_alike_in_each(monkeypatch, capsys):
    monkeypatch.setenv("COLUMNS", "200")  # one line per option

    def entries(command: str) -> str:
        with pytest.raises(SystemExit):
            main([command, "--help"])
        return capsys.readouterr().out

    shared = {
        r"INDEX\s+the index file": ("query", "evaluate", "info"),
        r"--kinds KIND \[KIND \.\.\.\]\s+descriptor kinds, among ": ("index", "evaluate", "demo"),
        r"--jobs N\s+worker processes": ("index", "demo"),
        r"--progress, --no-progress\s+progress bar on standard error \(default: when it is a "
        r"terminal\)": ("index", "demo"),
    }
    for entry, commands in shared.items():
        for command in commands:
            assert re.search(rf"^  {entry}", entries(command), re.MULTILINE), (entry, command)
    for command in ("index", "demo"):
        argv = [command, "--jobs", "0"] + (["a", "b.sqlite"] if command == "index" else [])
        assert main(argv) == 2
        _one_error_line(capsys, "argument --jobs: must be an integer >= 1, got 0")


def test_ctrl_c_exits_130(built, tmp_path, monkeypatch, capsys):
    labels, _, _ = built

    def interrupted(*args, **options):
        raise KeyboardInterrupt

    monkeypatch.setattr(retrieval.cli, "build_index", interrupted)
    assert main(["index", str(labels), str(tmp_path / "i.sqlite")]) == 130
    assert capsys.readouterr().err == f"{PROG}: interrupted\n"


# ----------------------------------------------------------------------------------------------
# demo

#: A demo of a few seconds: two classes of two, one cheap kind, no worker processes.
QUICK_DEMO = ["--per-class", "2", "--classes", "torus", "ellipsoid", "--kinds", "shape_dna"]
DEMO_FILES = {
    "collection",
    "collection/labels.csv",
    "collection/meshes",
    *(f"collection/meshes/{c}_{i:03d}.off" for c in ("torus", "ellipsoid") for i in range(2)),
    "index.sqlite",
    "table.txt",
    "evaluation.json",
    "evaluation.csv",
    "precision_recall.png",
    "distance_matrix_shape_dna.png",
    "report.html",
}


@pytest.mark.slow
def test_demo_writes_its_folder_and_leaves_a_usable_index(tmp_path, capsys):
    out = tmp_path / "a" / "out"
    assert main(["demo", "--out", str(out), "--jobs", "1", "--no-progress", *QUICK_DEMO]) == 0
    assert _tree(tmp_path) == {"a", "a/out"} | {f"a/out/{name}" for name in DEMO_FILES}
    captured = capsys.readouterr()
    table = (out / "table.txt").read_text()
    assert table in captured.out and captured.err == ""
    # The index was moved with the folder and points at the collection where it now lies.
    assert main(["evaluate", str(out / "index.sqlite")]) == 0
    assert capsys.readouterr().out == table
    with retrieval.Index(out / "index.sqlite") as index:
        assert index.root == (out / "collection").resolve()
        assert all(model.file.is_file() for model in index.models())
        assert index.labels() == ("torus", "torus", "ellipsoid", "ellipsoid")
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert list(evaluation["kinds"]) == ["shape_dna"]


@pytest.mark.parametrize("existing", [False, True])
def test_a_failed_or_interrupted_demo_leaves_the_folder_as_it_was(
    tmp_path, monkeypatch, capsys, existing
):
    out = tmp_path / "out"
    if existing:
        out.mkdir()
        (out / "table.txt").write_text("an older run")
    # Refused once the collection is written into the staging folder, or interrupted there.
    failure = retrieval.RetrievalError("build_index: refused for the test")
    if existing:
        failure = KeyboardInterrupt()

    def fail(*args, **options):
        raise failure

    monkeypatch.setattr(retrieval.cli, "build_index", fail)
    argv = ["demo", "--out", str(out), "--jobs", "1", "--per-class", "2", "--classes", "torus"]
    assert main(argv) == (130 if existing else 2)
    if existing:
        assert capsys.readouterr().err == f"{PROG}: interrupted\n"
        assert _tree(tmp_path) == {"out", "out/table.txt"}
        assert (out / "table.txt").read_text() == "an older run"
    else:
        _one_error_line(capsys, "build_index: refused for the test")
        assert _tree(tmp_path) == set()


# ----------------------------------------------------------------------------------------------
# The entry points as a user runs them


def test_the_console_script_is_retrieval_cli_main():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    scripts = tomllib.loads((REPOSITORY / "pyproject.toml").read_text())["project"]["scripts"]
    module, name = scripts[PROG].split(":")
    assert module == "retrieval.cli" and getattr(retrieval.cli, name) is main


@pytest.mark.slow
def test_python_m_retrieval_as_a_process(built, tmp_path):
    env = {"PYTHONPATH": str(REPOSITORY), "MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"}

    def run(*argv):
        return subprocess.run(
            [sys.executable, "-m", "retrieval", *argv],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )

    done = run("--help")
    assert done.returncode == 0 and done.stdout.startswith(f"usage: {PROG} ")
    for command in ("index", "query", "evaluate", "info", "demo"):
        assert f"\n    {command} " in done.stdout
    done = run("info", str(built[1]))
    assert done.returncode == 0 and done.stdout.startswith(f"index {built[1]} ")
    done = run("evaluate", str(built[1]), "--kinds", "wks")
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.startswith(f"{PROG}: error: ") and done.stderr.count("\n") == 1


def test_evaluate_html_images_in_a_folder(built, tmp_path, capsys):
    _, index, _ = built
    page = tmp_path / "out" / "r.html"
    argv = ["evaluate", str(index), "--kinds", "hks", "--html", str(page), "--top-k", "2"]
    assert main([*argv, "--html-images", "folder"]) == 0
    html = page.read_text()
    # No picture inside the page: the 6 thumbnails and the 2 plots are files beside it.
    assert "data:image/png" not in html
    files = sorted((tmp_path / "out" / "r_files").iterdir())
    assert len(files) == 6 + 2 and all(f.read_bytes().startswith(b"\x89PNG") for f in files)
    assert all(f"r_files/{f.name}" in html for f in files)
    capsys.readouterr()
    assert main([*argv, "--html-images", "svg"]) == 2
    assert "--html-images" in capsys.readouterr().err
