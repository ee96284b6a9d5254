"""Eigensolver benchmark: nodalgraph against LaPy and plain SciPy, side by side.

    python benchmarks/bench_eigensolve.py                      # fem_linear on icospheres 5, 6, 7
    python benchmarks/bench_eigensolve.py --kinds fem_cubic --subdivisions 5
    python benchmarks/bench_eigensolve.py --subdivisions 5 --repeats 5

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


def worker(kind: str, subdivisions: int, method: str, k: int, out: Path) -> None:
    """One timed eigensolve; writes the eigenvalues and a JSON line of figures to `out`."""
    import nodalgraph as ng

    mesh = ng.icosphere(subdivisions)
    op = ng.laplacian(mesh, kind)
    if method == "lapy":
        from lapy import Solver, TriaMesh

        lapy_solver = Solver(TriaMesh(mesh.vertices, mesh.faces), use_cholmod=True, lump=False)
    else:
        import cholespy  # noqa: F401  (imported before the clock, as LaPy imports CHOLMOD)
    before = _peak_mb()
    start = time.perf_counter()
    if method == "nodalgraph":
        values = ng.eigensolve(op, k).eigenvalues
    elif method == "nodalgraph-arpack":
        values = ng.eigensolve(op, k, solver="arpack").eigenvalues
    elif method == "lapy":
        values, _ = lapy_solver.eigs(k)
    elif method == "scipy-superlu":
        import scipy.sparse.linalg as spla

        values, _ = spla.eigsh(op.stiffness.tocsc(), k, M=op.mass.tocsc(), sigma=-0.01)
    else:
        raise SystemExit(f"unknown method {method!r}; choose from {METHODS}")
    seconds = time.perf_counter() - start
    np.save(out.with_suffix(".npy"), np.sort(np.asarray(values)))
    figures = {
        "seconds": seconds,
        "peak_mb": _peak_mb(),
        "before_mb": before,
        "n_dofs": op.n_dofs,
        "n_vertices": mesh.n_vertices,
    }
    out.write_text(json.dumps(figures))


def _run(kind, subdivisions, method, k, workdir: Path, index: int):
    out = workdir / f"{kind}-{subdivisions}-{method}-{index}.json"
    command = [
        sys.executable,
        __file__,
        "--worker",
        kind,
        str(subdivisions),
        method,
        str(k),
        str(out),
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


def _print_row(kind, subdivisions, method, runs, values, errors, peer) -> None:
    if method in errors:
        print(f"{kind:<12} {subdivisions:>9} {'':>8} {method:<18} failed: {errors[method]}")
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
        f"{kind:<12} {method_runs[0]['n_vertices']:>9,} {method_runs[0]['n_dofs']:>8,} "
        f"{method:<18} {np.median(seconds):>9.2f} {min(seconds):>7.2f} "
        f"{peak:>8.0f} {solve:>8.0f} {share:>6}  {difference}",
        flush=True,
    )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kinds", default="fem_linear", help="comma-separated operator kinds")
    parser.add_argument(
        "--subdivisions", default="5,6,7", help="icosphere subdivisions (5: 10,242 vertices)"
    )
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--k", type=int, default=50)
    parser.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        kind, subdivisions, method, k, out = args.worker
        worker(kind, int(subdivisions), method, int(k), Path(out))
        return

    load = os.getloadavg()
    print(
        f"# k={args.k}, one BLAS thread, {args.repeats} repeats, {os.cpu_count()} cores, "
        f"load average at start {load[0]:.2f}"
    )
    header = (
        f"{'kind':<12} {'vertices':>9} {'n_dofs':>8} {'method':<18} {'median s':>9} "
        f"{'min s':>7} {'peak MB':>8} {'solve MB':>8} {'share':>6}  max|dl|/l vs peer"
    )
    print(header)
    print("-" * len(header))
    methods = args.methods.split(",")
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        for kind in args.kinds.split(","):
            peer = PEER.get(kind, DEFAULT_PEER)
            kind_methods = [m for m in methods if m != "lapy" or kind == "fem_linear"]
            for subdivisions in (int(s) for s in args.subdivisions.split(",")):
                # Repeats go round the methods, so that a change of the machine's load during
                # the runs falls on every method alike.
                runs = {method: [] for method in kind_methods}
                values, errors = {}, {}
                for index in range(args.repeats):
                    for method in kind_methods:
                        if method in errors:
                            continue
                        figures, result = _run(kind, subdivisions, method, args.k, workdir, index)
                        if figures is None:
                            errors[method] = result
                        else:
                            runs[method].append(figures)
                            values[method] = result
                for method in kind_methods:
                    _print_row(kind, subdivisions, method, runs, values, errors, peer)
    load = os.getloadavg()
    print(f"# load average at end {load[0]:.2f} (other engineers share this machine)")


if __name__ == "__main__":
    main()
