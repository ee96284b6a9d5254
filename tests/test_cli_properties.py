"""Property tests of the three commands.

Arguments are drawn piece by piece, each piece valid or not; the property: a valid argument list
exits 0 with the promised files and nothing else, an invalid one exits 2 with exactly one line on
stderr naming an argument and leaves the folder as it was; never a traceback, another status, a
hang, or a leftover file or folder. A valid list runs as a user runs it (a subprocess with a
timeout: the work dominates its cost); an invalid one calls the command's ``main`` in this
process, with stderr and the warnings Python would print collected, since its cost would be the
interpreter's start-up alone (test_cli.py runs invalid arguments of each command as processes).
The budgets are small; HYPOTHESIS_PROFILE=thorough runs more.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import os
import re
import subprocess
import sys
import tempfile
import traceback
import warnings
from pathlib import Path

import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

import nodalgraph as ng

#: The longest a run drawn here may take on a loaded two-core machine before it counts as a hang.
TIMEOUT = 600


def _piece(valid: dict, invalid: dict):
    """One option's value: (argv words, valid?) drawn from the two tables."""
    return st.one_of(
        st.sampled_from([(words, True) for words in valid.values()]),
        st.sampled_from([(words, False) for words in invalid.values()]),
    )


OUT_VALID = {"new": ["--out", "out"], "nested": ["--out", "new/deeper/out"], "here": ["--out", "."]}
OUT_INVALID = {
    "empty": ["--out", ""],
    "file": ["--out", "a_file"],
    "under a file": ["--out", "a_file/out"],
    "no value": ["--out"],
}


def _run(module: str, argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    root = str(Path(ng.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([root, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["MPLBACKEND"] = "Agg"
    return subprocess.run(
        [sys.executable, "-m", module, *argv],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )


#: The warnings a fresh interpreter does not print (Python's default warning filters).
SILENT_BY_DEFAULT = (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning)


def _run_here(module: str, argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """`module`'s ``main(argv)`` in this process, in `cwd`, as `_run` would report it.

    stderr holds what the command wrote there and the warnings a fresh interpreter would have
    printed; an exception other than the command's own exits is a traceback and status 1, as
    ``python -m`` gives.
    """
    command = importlib.import_module(module)
    if hasattr(command, "__path__"):  # a package: python -m runs its __main__
        command = importlib.import_module(f"{module}.__main__")
    out, err = io.StringIO(), io.StringIO()
    with (
        pytest.MonkeyPatch.context() as patch,
        warnings.catch_warnings(record=True) as caught,
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
    ):
        patch.chdir(cwd)
        warnings.simplefilter("default")
        for category in SILENT_BY_DEFAULT:
            warnings.simplefilter("ignore", category)
        try:
            status = command.main(argv)
        except SystemExit as exc:
            status = exc.code if isinstance(exc.code, int) else 1
        except Exception:  # noqa: BLE001 - what the user would see: a traceback
            traceback.print_exc(file=err)
            status = 1
    shown = "".join(
        warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught
    )
    return subprocess.CompletedProcess(argv, status, out.getvalue(), shown + err.getvalue())


def _tree(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def _check(module: str, prog: str, argv: list[str], valid: bool, out_files) -> None:
    """Run `module` with `argv` in a fresh folder holding one file, and check the property."""
    event("valid arguments" if valid else "invalid arguments")
    with tempfile.TemporaryDirectory() as scratch:
        cwd = Path(scratch)
        (cwd / "a_file").write_text("kept")
        done = (_run if valid else _run_here)(module, argv, cwd)
        assert "Traceback" not in done.stderr, done.stderr
        if valid:
            assert done.returncode == 0, (argv, done.stderr)
            out = argv[argv.index("--out") + 1] if "--out" in argv else None
            folder = Path(out)
            expected = {"a_file"} | {str(p) for p in folder.parents if str(p) != "."}
            expected |= {str(folder)} if out != "." else set()
            expected |= {os.path.normpath(folder / name) for name in out_files}
            assert _tree(cwd) == expected, argv
        else:
            lines = done.stderr.splitlines()
            assert done.returncode == 2, (argv, done.stderr)
            assert len(lines) == 1 and lines[0].startswith(f"{prog}: error: "), done.stderr
            assert re.search(r"argument --\w+|unrecognized arguments: --|--\w+ ", lines[0])
            assert _tree(cwd) == {"a_file"}, argv
        assert (cwd / "a_file").read_text() == "kept"


DEMO_FILES = ("eigenfunctions.png", "nodal_domains.png", "segmentation.ply", "eigenvalues.txt")


@st.composite
def demo_arguments(draw):
    out = draw(_piece(OUT_VALID, OUT_INVALID))
    # The coarse built-in sphere and a linear operator: a valid run takes seconds.
    shape = draw(_piece({"sphere": ["--shape", "sphere"]}, {"teapot": ["--shape", "teapot"]}))
    kind = draw(
        _piece(
            {k: ["--kind", k] for k in ("fem_linear", "meyer", "graph", "levy_vallet")},
            {"nope": ["--kind", "nope"], "empty": ["--kind", ""]},
        )
    )
    k = draw(
        _piece(
            {"2": ["--k", "2"], "5": ["--k", "5"]},
            {"1": ["--k", "1"], "x": ["--k", "x"], "big": ["--k", "100000"], "-3": ["--k", "-3"]},
        )
    )
    seed = draw(
        _piece({"none": [], "7": ["--seed", "7"]}, {"-1": ["--seed", "-1"], "x": ["--seed", "x"]})
    )
    extra = draw(_piece({"none": []}, {"flag": ["--frobnicate"]}))
    pieces = draw(st.permutations([out, shape, kind, k, seed, extra]))
    return [word for words, _ in pieces for word in words], all(ok for _, ok in pieces)


@pytest.mark.slow
@settings(max_examples=8)
@given(demo_arguments())
def test_demo_command_line(drawn):
    argv, valid = drawn
    if "--out" not in argv:
        argv, valid = argv + OUT_VALID["new"], valid
    _check("nodalgraph.demo", "nodalgraph-demo", argv, valid, DEMO_FILES)


VALIDATION_FILES = (
    "figure1_curved_rectangle.png",
    "figure2_eigenfunction_2.png",
    "figure3_rectangle.png",
    "figure4_sphere.png",
    "errors_rectangle_uniform.png",
    "errors_rectangle_jittered_grid.png",
    "errors_rectangle_graded.png",
    "errors_rectangle_equilateral.png",
    "errors_cylinder_uniform.png",
    "errors_cylinder_jittered.png",
    "errors_cylinder_jittered_grid.png",
    "errors_cylinder_graded.png",
    "table.md",
    "errors.csv",
)


@st.composite
def validation_arguments(draw):
    out = draw(_piece(OUT_VALID, OUT_INVALID))
    k = draw(_piece({"2": ["--k", "2"]}, {"0": ["--k", "0"], "big": ["--k", "100000"]}))
    vertices = draw(
        _piece(
            {"40": ["--vertices", "40"]},
            {
                "5": ["--vertices", "5"],
                "huge": ["--vertices", "10000000"],
                "x": ["--vertices", "x"],
            },
        )
    )
    kinds = draw(
        _piece(
            {"linear": ["--kinds", "fem_linear"]},
            {"nope": ["--kinds", "nope"], "none": ["--kinds"], "mixed": ["--kinds", "graph", "x"]},
        )
    )
    boundary = draw(
        _piece({"dirichlet": ["--boundary", "dirichlet"]}, {"robin": ["--boundary", "robin"]})
    )
    pieces = draw(st.permutations([out, k, vertices, kinds, boundary]))
    # --kinds takes the words up to the next option: keep it last, as a user would.
    pieces = sorted(pieces, key=lambda piece: piece[0][:1] == ["--kinds"])
    argv = [word for words, _ in pieces for word in words] + ["--quiet"]
    return argv, all(ok for _, ok in pieces)


@pytest.mark.slow
@settings(max_examples=6)
@given(validation_arguments())
def test_validation_command_line(drawn):
    argv, valid = drawn
    _check("nodalgraph.validation", "nodalgraph-validation", argv, valid, VALIDATION_FILES)


@st.composite
def studies_arguments(draw):
    out = draw(_piece(OUT_VALID, OUT_INVALID))
    only = draw(
        _piece(
            {"counts": ["--only", "counts"]},
            {"nope": ["--only", "nope"], "empty": ["--only", ""], "mixed": ["--only", "counts,x"]},
        )
    )
    data = draw(_piece({"found": []}, {"missing": ["--data", "missing"]}))
    cache = draw(_piece({"none": []}, {"file": ["--cache", "a_file"]}))
    pieces = draw(st.permutations([out, only, data, cache]))
    # --small always: the full studies take hours.
    argv = ["--small", *(word for words, _ in pieces for word in words)]
    return argv, all(ok for _, ok in pieces)


@pytest.mark.slow
@settings(max_examples=6)
@given(studies_arguments())
def test_studies_command_line(drawn):
    argv, valid = drawn
    if "--out" not in argv:
        valid = False  # --out is required
    _check(
        "nodalgraph.studies",
        "nodalgraph-studies",
        argv,
        valid,
        ("fig06_domain_counts.png", "results.json"),
    )
