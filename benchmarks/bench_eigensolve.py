"""Eigensolver benchmark: nodalgraph against LaPy and plain SciPy, side by side.

    python benchmarks/bench_eigensolve.py                      # fem_linear on icospheres 5, 6, 7
    python benchmarks/bench_eigensolve.py --kinds fem_cubic --subdivisions 5
    python benchmarks/bench_eigensolve.py --subdivisions 5 --repeats 5
    python benchmarks/bench_eigensolve.py --meshes ../shared/data/models/closed --k 10,50 \
        --methods lapy,nodalgraph --inner 5          # real meshes, in-process repeats

Every run is a fresh subprocess pinned to one BLAS thread, so that its peak resident memory
(``ru_maxrss``, which counts the C allocations of CHOLMOD, SuperLU and ARPACK that tracemalloc
misses) belongs to that run alone. Only the eigensolve is timed (the mesh and the matrices are
built before the clock starts); the table reports the median of the repeats, the peak memory of
the worker process, the median over the rounds of the time as a share of the peer's time in the
same round, and the largest relative eigenvalue difference from the peer of the row's kind (LaPy
for ``fem_linear``, SciPy's eigsh with SuperLU otherwise).

Methods:

- ``nodalgraph``: ``ng.eigensolve(op, k)`` (block shift-invert Lanczos with cholespy);
- ``nodalgraph-arpack``: ``ng.eigensolve(op, k, solver="arpack")``, ARPACK with cholespy;
- ``lapy``: LaPy 1.7, ``Solver(TriaMesh(v, f), use_cholmod=True, lump=False).eigs(k)``
  (fem_linear only: LaPy has no cubic elements);
- ``scipy-superlu``: ``scipy.sparse.linalg.eigsh(A, k, M=B, sigma=-0.01)``, which factorises
  ``A - sigma B`` with SuperLU, as LaPy does without CHOLMOD.

``--meshes`` takes mesh files or folders of them (every file ``load_mesh`` reads) in place of the
icospheres. Below about 20,000 vertices a solve takes tens of milliseconds, too short for one
timing per process on a shared machine: ``--inner N`` times N solves in each worker process,
after one untimed solve, and a round's figure is their median.

LaPy and scikit-sparse are peers of the benchmark only, never dependencies of nodalgraph.
"""

from __future__ import annotations

import os

for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_variable] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

METHODS = ("nodalgraph", "nodalgraph-arpack", "lapy", "scipy-superlu")
PEER = {"fem_linear": "lapy"}
DEFAULT_PEER = "scipy-superlu"


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _mesh(source: str):
    """An icosphere for a number of subdivisions, else the mesh file `source`."""
    import nodalgraph as ng

    return ng.icosphere(int(source)) if source.isdigit() else ng.load_mesh(source)


def _solve_once(method: str, op, k: int, lapy_solver):
    import nodalgraph as ng

    if method == "nodalgraph":
        return ng.eigensolve(op, k).eigenvalues
    if method == "nodalgraph-arpack":
        return ng.eigensolve(op, k, solver="arpack").eigenvalues
    if method == "lapy":
        return lapy_solver.eigs(k)[0]
    if method == "scipy-superlu":
        import scipy.sparse.linalg as spla

        return spla.eigsh(op.stiffness.tocsc(), k, M=op.mass.tocsc(), sigma=-0.01)[0]
    raise SystemExit(f"unknown method {method!r}; choose from {METHODS}")


def worker(kind: str, source: str, method: str, k: int, out: Path, inner: int = 1) -> None:
    """Timed eigensolves; writes the eigenvalues and a JSON line of figures to `out`.

    With ``inner > 1``: one untimed solve, then the median of `inner` timed ones.
    """
    import nodalgraph as ng

    mesh = _mesh(source)
    op = ng.laplacian(mesh, kind)
    lapy_solver = None
    if method == "lapy":
        from lapy import Solver, TriaMesh

        lapy_solver = Solver(TriaMesh(mesh.vertices, mesh.faces), use_cholmod=True, lump=False)
    else:
        import cholespy  # noqa: F401  (imported before the clock, as LaPy imports CHOLMOD)
    before = _peak_mb()
    if inner > 1:
        _solve_once(method, op, k, lapy_solver)
    timings = []
    for _ in range(inner):
        start = time.perf_counter()
        values = _solve_once(method, op, k, lapy_solver)
        timings.append(time.perf_counter() - start)
    seconds = float(np.median(timings))
    np.save(out.with_suffix(".npy"), np.sort(np.asarray(values)))
    figures = {
        "seconds": seconds,
        "peak_mb": _peak_mb(),
        "before_mb": before,
        "n_dofs": op.n_dofs,
        "n_vertices": mesh.n_vertices,
    }
    out.write_text(json.dumps(figures))


def _run(kind, source, method, k, workdir: Path, index: int, inner: int = 1):
    out = workdir / f"{kind}-{Path(source).name}-{k}-{method}-{index}.json"
    command = [
        sys.executable,
        __file__,
        "--worker",
        kind,
        str(source),
        method,
        str(k),
        str(out),
        str(inner),
    ]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        message = done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "failed"
        return None, message
    return json.loads(out.read_text()), np.load(out.with_suffix(".npy"))


def _relative_difference(values, reference):
    """max |values - reference| / max(|reference|, reference[1]): floored at the first nonzero
    eigenvalue, since lambda_0 = 0 has no relative accuracy."""
    floor = abs(reference[1]) if reference.size > 1 else 1.0
    return float(np.max(np.abs(values - reference) / np.maximum(np.abs(reference), floor)))


def _label(source: str, k: int) -> str:
    name = f"ico{source}" if source.isdigit() else Path(source).name.split(".")[0]
    return f"{name[:14]} k={k}"


def _print_row(kind, source, k, method, runs, values, errors, peer) -> None:
    label = _label(source, k)
    if method in errors:
        print(f"{kind:<12} {label:<20} {'':>9} {'':>8} {method:<18} failed: {errors[method]}")
        return
    method_runs, peer_runs = runs[method], runs.get(peer, [])
    seconds = [r["seconds"] for r in method_runs]
    # Each round runs every method once, within a minute or two: the ratio of a round's two
    # times cancels most of the drift of this shared machine's speed between rounds.
    if method != peer and peer_runs and len(peer_runs) == len(method_runs):
        ratios = [m["seconds"] / q["seconds"] for m, q in zip(method_runs, peer_runs, strict=True)]
        share = f"{np.median(ratios):.0%}"
    else:
        share = "-"
    peak = max(r["peak_mb"] for r in method_runs)
    solve = max(r["peak_mb"] - r["before_mb"] for r in method_runs)
    if method == peer:
        difference = "peer"
    elif peer in values:
        difference = f"{_relative_difference(values[method], values[peer]):.1e}"
    else:
        difference = "no peer"
    print(
        f"{kind:<12} {label:<20} {method_runs[0]['n_vertices']:>9,} "
        f"{method_runs[0]['n_dofs']:>8,} "
        f"{method:<18} {np.median(seconds):>9.3f} {min(seconds):>7.3f} "
        f"{peak:>8.0f} {solve:>8.0f} {share:>6}  {difference}",
        flush=True,
    )


def _mesh_files(paths) -> list[str]:
    """The mesh files among `paths`, folders expanded (sorted), for ``--meshes``."""
    suffixes = {".off", ".obj", ".ply", ".stl"}
    files = []
    for path in map(Path, paths):
        if path.is_dir():
            found = sorted(
                p
                for p in path.iterdir()
                if p.is_file() and Path(p.name.removesuffix(".gz")).suffix.lower() in suffixes
            )
            if not found:
                raise ValueError(f"--meshes: no mesh files (.off, .obj, .ply, .stl) in {path}")
            files.extend(str(p) for p in found)
        elif path.is_file():
            files.append(str(path))
        else:
            raise ValueError(f"--meshes: {path} is neither a file nor a folder")
    return files


def _compare(kind, source, k, methods, peer, args, workdir) -> None:
    """Every method on one mesh and k, `args.repeats` rounds; prints a row per method."""
    # Repeats go round the methods, so that a change of the machine's load during the runs
    # falls on every method alike.
    runs = {method: [] for method in methods}
    values, errors = {}, {}
    for index in range(args.repeats):
        for method in methods:
            if method in errors:
                continue
            figures, result = _run(kind, source, method, k, workdir, index, args.inner)
            if figures is None:
                errors[method] = result
            else:
                runs[method].append(figures)
                values[method] = result
    for method in methods:
        _print_row(kind, source, k, method, runs, values, errors, peer)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kinds", default="fem_linear", help="comma-separated operator kinds")
    parser.add_argument(
        "--subdivisions", default="5,6,7", help="icosphere subdivisions (5: 10,242 vertices)"
    )
    parser.add_argument(
        "--meshes",
        nargs="+",
        help="mesh files or folders of them, in place of the icospheres",
    )
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--k", default="50", help="comma-separated numbers of eigenpairs")
    parser.add_argument(
        "--inner", type=int, default=1, help="timed solves per worker process (median)"
    )
    parser.add_argument("--worker", nargs=6, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        kind, source, method, k, out, inner = args.worker
        worker(kind, source, method, int(k), Path(out), int(inner))
        return

    methods = args.methods.split(",")
    unknown = sorted(set(methods) - set(METHODS))
    if unknown:
        parser.error(f"unknown methods {unknown}; choose from {', '.join(METHODS)}")
    try:
        ks = [int(k) for k in args.k.split(",")]
        sources = (
            _mesh_files(args.meshes)
            if args.meshes
            else [str(int(s)) for s in args.subdivisions.split(",")]
        )
    except ValueError as exc:
        parser.error(str(exc))
    load = os.getloadavg()
    print(
        f"# k={args.k}, one BLAS thread, {args.repeats} repeats of {args.inner} solves, "
        f"{os.cpu_count()} cores, load average at start {load[0]:.2f}"
    )
    header = (
        f"{'kind':<12} {'mesh':<20} {'vertices':>9} {'n_dofs':>8} {'method':<18} "
        f"{'median s':>9} {'min s':>7} {'peak MB':>8} {'solve MB':>8} {'share':>6}  "
        "max|dl|/l vs peer"
    )
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        for kind in args.kinds.split(","):
            peer = PEER.get(kind, DEFAULT_PEER)
            kind_methods = [m for m in methods if m != "lapy" or kind == "fem_linear"]
            for source in sources:
                for k in ks:
                    _compare(kind, source, k, kind_methods, peer, args, workdir)
    load = os.getloadavg()
    print(f"# load average at end {load[0]:.2f} (other engineers share this machine)")


if __name__ == "__main__":
    main()
