"""The three commands end by the convention of `nodalgraph.cli`: exit 0 with every promised file,
2 with one line on stderr for a bad argument, 1 when part of the work failed, 130 on Ctrl-C; never
a file or folder left behind by a run that did not succeed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import nodalgraph as ng
from nodalgraph.demo import main as demo
from nodalgraph.studies.__main__ import main as studies
from nodalgraph.validation.__main__ import main as validation

#: A demo run of a few seconds: the coarse sphere and six eigenpairs.
QUICK_DEMO = ["--shape", "sphere", "--kind", "fem_linear", "--k", "6"]
#: A validation run of a few seconds.
QUICK_VALIDATION = ["--k", "3", "--vertices", "50", "--kinds", "fem_linear", "--quiet"]
DEMO_FILES = {"eigenfunctions.png", "nodal_domains.png", "segmentation.ply", "eigenvalues.txt"}


def _tree(folder: Path) -> set[str]:
    """Every file and folder under `folder`, hidden ones included, relative to it."""
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def _one_error_line(capsys, prog: str, *fragments: str) -> str:
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"{prog}: error: "), err
    for fragment in fragments:
        assert fragment in lines[0], err
    return lines[0]


BAD_ARGUMENTS = [
    (demo, "nodalgraph-demo", ["--k", "1"], "argument --k"),
    (demo, "nodalgraph-demo", ["--k", "x"], "argument --k"),
    (demo, "nodalgraph-demo", ["--k", "100000", *QUICK_DEMO[:4]], "argument --k: 100000"),
    (demo, "nodalgraph-demo", ["--seed", "-1"], "argument --seed"),
    (demo, "nodalgraph-demo", ["--shape", "teapot"], "argument --shape"),
    (demo, "nodalgraph-demo", ["--kind", "nope"], "argument --kind"),
    (demo, "nodalgraph-demo", ["--out", ""], "argument --out"),
    (demo, "nodalgraph-demo", ["--out", "x" * 300], "File name too long"),
    (demo, "nodalgraph-demo", ["--out", f"a/{'x' * 300}/b", *QUICK_DEMO], "is longer than"),
    (demo, "nodalgraph-demo", ["--frobnicate"], "unrecognized arguments: --frobnicate"),
    (validation, "nodalgraph-validation", ["--kinds", "nope"], "argument --kinds"),
    (validation, "nodalgraph-validation", ["--kinds"], "argument --kinds"),
    (validation, "nodalgraph-validation", ["--k", "100000"], "argument --k: 100000"),
    (validation, "nodalgraph-validation", ["--k", "0"], "argument --k"),
    (validation, "nodalgraph-validation", ["--vertices", "5"], "argument --vertices"),
    (validation, "nodalgraph-validation", ["--vertices", "10**9"], "argument --vertices"),
    (validation, "nodalgraph-validation", ["--vertices", "1000000000"], "argument --vertices"),
    (validation, "nodalgraph-validation", ["--boundary", "robin"], "argument --boundary"),
    (validation, "nodalgraph-validation", ["--out", ""], "argument --out"),
    (studies, "nodalgraph-studies", [], "--out"),
    (studies, "nodalgraph-studies", ["--out", "s", "--only", "nope"], "argument --only"),
    (studies, "nodalgraph-studies", ["--out", "s", "--only", ""], "argument --only"),
    (studies, "nodalgraph-studies", ["--out", "s", "--data", "missing"], "--data"),
    (studies, "nodalgraph-studies", ["--out", ""], "argument --out"),
]


@pytest.mark.parametrize(
    ("main", "prog", "argv", "fragment"),
    BAD_ARGUMENTS,
    ids=[f"{prog}{' '.join(argv)}"[:60] for _, prog, argv, _ in BAD_ARGUMENTS],
)
def test_bad_argument_is_one_line_exit_2_and_nothing_written(
    tmp_path, monkeypatch, capsys, main, prog, argv, fragment
):
    monkeypatch.chdir(tmp_path)  # where the default --out (and a '' one) would go
    assert main(argv) == 2
    _one_error_line(capsys, prog, fragment)
    assert _tree(tmp_path) == set()


@pytest.mark.parametrize(
    ("main", "prog"),
    [
        (demo, "nodalgraph-demo"),
        (validation, "nodalgraph-validation"),
        (studies, "nodalgraph-studies"),
    ],
)
def test_out_that_is_a_file_or_lies_under_one(tmp_path, monkeypatch, capsys, main, prog):
    monkeypatch.chdir(tmp_path)
    a_file = tmp_path / "a_file"
    a_file.write_text("kept")
    # Root may write anywhere, but not under a regular file.
    for out, fragment in [(a_file, "a_file is a file"), (a_file / "sub" / "out", "a_file is a")]:
        assert main(["--out", str(out)]) == 2
        _one_error_line(capsys, prog, "argument --out", fragment)
    assert _tree(tmp_path) == {"a_file"} and a_file.read_text() == "kept"


def test_demo_out_under_a_file_names_it(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    assert demo(["--out", str(a_file / "out"), *QUICK_DEMO]) == 2
    _one_error_line(capsys, "nodalgraph-demo", "argument --out", f"{a_file} is a file")


def test_cache_that_is_a_file(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    assert studies(["--out", str(tmp_path / "s"), "--cache", str(a_file)]) == 2
    _one_error_line(capsys, "nodalgraph-studies", "argument --cache")
    assert _tree(tmp_path) == {"a_file"}


def test_demo_writes_its_files_into_a_new_nested_folder(tmp_path, capsys):
    out = tmp_path / "a" / "b"
    assert demo(["--out", str(out), *QUICK_DEMO]) == 0
    assert _tree(tmp_path) == {"a", "a/b"} | {f"a/b/{name}" for name in DEMO_FILES}
    captured = capsys.readouterr()
    assert captured.err == ""
    assert {line for line in captured.out.splitlines() if line.startswith("wrote")} == {
        f"wrote {out / name}" for name in DEMO_FILES
    }
    # icosphere(4): the first eigenvalues of the unit sphere, 0 and 2 (three times), to O(h^2).
    assert np.allclose(np.loadtxt(out / "eigenvalues.txt"), [0, 2, 2, 2, 6, 6], atol=0.05)


def test_demo_into_an_existing_folder_keeps_other_files(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "eigenvalues.txt").write_text("an older run")
    assert demo(["--out", str(tmp_path), *QUICK_DEMO]) == 0
    assert _tree(tmp_path) == DEMO_FILES | {"notes.txt"}
    assert (tmp_path / "notes.txt").read_text() == "mine"
    assert np.loadtxt(tmp_path / "eigenvalues.txt").shape == (6,)


def test_library_error_during_the_work_is_one_line_and_leaves_nothing(
    tmp_path, monkeypatch, capsys
):
    # The demo accepts its arguments, then the solver refuses: the run stops before writing.
    import nodalgraph.demo

    def refuse(operator, k):
        raise ng.SolverError(f"eigensolve: k={k} refused for the test")

    monkeypatch.setattr(nodalgraph.demo, "eigensolve", refuse)
    assert demo(["--out", str(tmp_path / "out"), *QUICK_DEMO]) == 2
    _one_error_line(capsys, "nodalgraph-demo", "eigensolve: k=6 refused for the test")
    assert _tree(tmp_path) == set()


def test_interrupt_while_writing_leaves_nothing(tmp_path, monkeypatch, capsys):
    import nodalgraph.demo

    def interrupted(*args, **options):
        raise KeyboardInterrupt

    # The first picture is written, then Ctrl-C: neither it nor the staging folder may remain.
    monkeypatch.setattr(nodalgraph.demo, "render_nodal_domains", interrupted)
    assert demo(["--out", str(tmp_path / "out"), *QUICK_DEMO]) == 130
    assert capsys.readouterr().err == "nodalgraph-demo: interrupted\n"
    assert _tree(tmp_path) == set()


def test_interrupt_keeps_an_existing_folder_as_it_was(tmp_path, monkeypatch):
    import nodalgraph.demo

    (tmp_path / "eigenvalues.txt").write_text("an older run")
    monkeypatch.setattr(
        nodalgraph.demo, "write_ply", lambda *a, **o: (_ for _ in ()).throw(KeyboardInterrupt)
    )
    assert demo(["--out", str(tmp_path), *QUICK_DEMO]) == 130
    assert _tree(tmp_path) == {"eigenvalues.txt"}
    assert (tmp_path / "eigenvalues.txt").read_text() == "an older run"


@pytest.mark.slow
def test_validation_exits_1_when_a_solve_fails_and_keeps_the_table(tmp_path, monkeypatch, capsys):
    import nodalgraph.validation.study as study

    solve = study.eigensolve

    def failing_on_the_sphere(operator, k):
        if operator.mesh.is_closed:
            raise ng.SolverError("eigensolve: no convergence (injected by the test)")
        return solve(operator, k)

    monkeypatch.setattr(study, "eigensolve", failing_on_the_sphere)
    out = tmp_path / "v"
    assert validation(["--out", str(out), *QUICK_VALIDATION]) == 1
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("nodalgraph-validation: error: 2 of 20 "), lines
    assert "fem_linear on the sphere: eigensolve: no convergence (injected" in lines[0]
    expected = {
        "figure1_curved_rectangle.png",
        "figure2_eigenfunction_3.png",
        "figure3_rectangle.png",
        "figure4_sphere.png",
        "table.md",
        "errors.csv",
    }
    assert expected <= _tree(out) and all(not name.startswith(".") for name in _tree(tmp_path))
    assert {str(out / name) for name in expected} <= set(captured.out.split())
    # The sphere's rows say why; the other cases were scored and written.
    assert "no convergence (injected by the test)" in (out / "table.md").read_text()
    rows = (out / "errors.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 * 2 * 9 and not any(row.startswith("sphere") for row in rows)


def _environment() -> dict:
    env = dict(os.environ)
    root = str(Path(ng.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([root, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.setdefault("MPLBACKEND", "Agg")
    return env


@pytest.mark.slow
def test_ctrl_c_of_a_running_command_exits_130_and_leaves_nothing(tmp_path):
    # A validation run long enough to be interrupted while its staging folder exists.
    argv = ["--out", "v", "--k", "60", "--vertices", "3000", "--quiet"]
    process = subprocess.Popen(
        [sys.executable, "-m", "nodalgraph.validation", *argv],
        cwd=tmp_path,
        # faulthandler: on SIGABRT the command prints where each of its threads is (below).
        env={**_environment(), "PYTHONFAULTHANDLER": "1"},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # A shell's background jobs ignore SIGINT; the command must get it as from a terminal.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob(".v.partial-*")) and process.poll() is None:
            assert time.monotonic() < deadline, "the run never started writing"
            time.sleep(0.05)
        process.send_signal(signal.SIGINT)
        try:
            out, err = process.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            # Rare (twice in the thirteen sessions' CI runs, never reproduced alone): say where
            # the command was, and what it printed, instead of a bare timeout.
            process.send_signal(signal.SIGABRT)
            out, err = process.communicate(timeout=30)
            pytest.fail(f"no exit within 120 s of SIGINT; the command's stderr:\n{err[-6000:]}")
    finally:
        process.kill()
    assert process.returncode == 130, err
    assert err == "nodalgraph-validation: interrupted\n" and out == ""
    assert _tree(tmp_path) == set()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("command", "argv", "fragment"),
    [
        ("nodalgraph.demo", ["--k", "100000", "--shape", "sphere"], "argument --k: 100000"),
        ("nodalgraph.validation", ["--kinds", "nope"], "argument --kinds"),
        ("nodalgraph.validation", ["--k", "100000"], "argument --k: 100000"),
        ("nodalgraph.studies", ["--out", "s", "--only", "nope"], "argument --only"),
    ],
)
def test_issue_examples_as_processes(tmp_path, command, argv, fragment):
    # The examples of issue 22 as a user types them: one line, status 2, no traceback, nothing.
    done = subprocess.run(
        [sys.executable, "-m", command, *argv],
        cwd=tmp_path,
        env=_environment(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2 and done.stdout == ""
    assert len(done.stderr.splitlines()) == 1 and fragment in done.stderr, done.stderr
    assert _tree(tmp_path) == set()
