"""Eigensolver sweep: the block method, ARPACK with cholespy and LaPy on a whole collection.

    /work/benchvenv/bin/python benchmarks/bench_eigen_sweep.py --out sweep.jsonl
    /work/benchvenv/bin/python benchmarks/bench_eigen_sweep.py --table sweep.jsonl

    # one part per core, into one file (each line is appended whole):
    bench="/work/benchvenv/bin/python benchmarks/bench_eigen_sweep.py --out sweep.jsonl"
    taskset -c 0 $bench --shard 1/2 & taskset -c 1 $bench --shard 2/2

The first command solves every mesh of ``--meshes`` (default: the 200 SHREC'07 watertight dev
models) and the icospheres of ``--icospheres`` for each ``--k`` with each method, and appends one
JSON line per mesh, k and method to ``--out`` as it goes: a run that is stopped keeps what it
measured, and a run started again on the same file skips what is there. The second prints the
table of such a file: per size band (vertices below 5,000, 5,000 to 10,000, 10,000 to 20,000,
above 20,000) and in total, the sum over the meshes of each method's median time and its ratio
to LaPy's, and the rows of the icospheres; ``auto`` is the method ``solver="auto"`` takes for
the mesh's size (`nodalgraph.eigen.BLOCK_MIN_DOFS`), with the time measured for that method.

Methods (``--methods``):

- ``block``: ``ng.eigensolve(op, k, solver="block")``, block shift-invert Lanczos with cholespy;
- ``arpack``: ``ng.eigensolve(op, k, solver="arpack")``, ARPACK with cholespy;
- ``auto``: ``ng.eigensolve(op, k)``;
- ``lapy``: LaPy, ``Solver(TriaMesh(v, f), use_cholmod=True, lump=False).eigs(k)``, the same
  P1 finite elements as the ``fem_linear`` operator (CHOLMOD through scikit-sparse).

How: one process, BLAS pinned to one thread before NumPy is imported. Each mesh is loaded once
and both operators are built before any clock starts, so a time is the eigensolve alone. For
each k the methods run in turn, ``--repeats`` rounds, the order rotated by one each round, so
that a change of the machine's load (it is shared) falls on every method alike; the table
reports medians. Memory: the process's resident high-water mark is reset before each solve
(Linux: ``5`` written to ``/proc/self/clear_refs``) and read after (``VmHWM``); ``solve MB`` is
its rise above the resident memory before the solve. Each line also holds the largest relative
eigenvalue difference from LaPy, ``max |l - l_lapy| / max(|l_lapy|, l_lapy[1])`` (floored at
the first nonzero eigenvalue, since lambda_0 = 0 has no relative accuracy).

LaPy and scikit-sparse are peers of the benchmark only, never dependencies of nodalgraph: see
benchmarks/README.md for their virtual environment.
"""

from __future__ import annotations

import os

for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_variable] = "1"

import argparse  # noqa: E402
import contextlib  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

METHODS = ("block", "arpack", "auto", "lapy")
BANDS = (
    (0, 5000, "< 5K"),
    (5000, 10000, "5-10K"),
    (10000, 20000, "10-20K"),
    (20000, None, "> 20K"),
)


def _default_meshes() -> Path:
    """NODALGRAPH_SHARED, else ../shared beside the checkout, else /work/shared (as the tests)."""
    beside = Path(__file__).resolve().parents[2] / "shared"
    root = Path(os.environ.get("NODALGRAPH_SHARED", beside if beside.exists() else "/work/shared"))
    return root / "data" / "shrec07_watertight_dev" / "meshes"


def _resident_mb(field: str) -> float:
    """``VmRSS`` or ``VmHWM`` of this process, in MB (Linux; NaN elsewhere)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def _reset_peak() -> None:
    with contextlib.suppress(OSError):
        Path("/proc/self/clear_refs").write_text("5")


def _solver(method: str, op, mesh, lapy_solver):
    """A function of k that runs `method` and returns the ascending eigenvalues."""
    import nodalgraph as ng

    if method == "lapy":
        return lambda k: np.sort(lapy_solver.eigs(k)[0])
    options = {"auto": {}, "block": {"solver": "block"}, "arpack": {"solver": "arpack"}}[method]
    return lambda k: ng.eigensolve(op, k, **options).eigenvalues


def _relative_difference(values, reference) -> float:
    floor = abs(reference[1]) if reference.size > 1 else 1.0
    return float(np.max(np.abs(values - reference) / np.maximum(np.abs(reference), floor)))


def measure(source: str, methods, ks, repeats: int, done: set, out: Path) -> None:
    """Every method on one mesh (a file, or ``ico<N>``) and each k; appends JSON lines."""
    import nodalgraph as ng

    if all((source, k, m) in done for k in ks for m in methods):
        return
    mesh = ng.icosphere(int(source[3:])) if source.startswith("ico") else ng.load_mesh(source)
    op = ng.laplacian(mesh, "fem_linear")
    lapy_solver = None
    if "lapy" in methods:
        from lapy import Solver, TriaMesh

        lapy_solver = Solver(TriaMesh(mesh.vertices, mesh.faces), use_cholmod=True, lump=False)
    solvers = {m: _solver(m, op, mesh, lapy_solver) for m in methods}
    for k in ks:
        todo = [m for m in methods if (source, k, m) not in done]
        if not todo or k >= mesh.n_vertices - 1:
            continue
        seconds = {m: [] for m in todo}
        rise = {m: [] for m in todo}
        values, failures = {}, {}
        for round_ in range(repeats):
            shift = round_ % len(todo)
            for method in todo[shift:] + todo[:shift]:
                if method in failures:
                    continue
                before = _resident_mb("VmRSS")
                _reset_peak()
                try:
                    with contextlib.redirect_stdout(io.StringIO()):
                        start = time.perf_counter()
                        values[method] = solvers[method](k)
                        seconds[method].append(time.perf_counter() - start)
                except ng.SolverError as exc:
                    failures[method] = str(exc)
                rise[method].append(_resident_mb("VmHWM") - before)
        reference = values.get("lapy")
        with out.open("a") as file:
            for method in todo:
                if method in failures:
                    record = {"source": source, "n_vertices": mesh.n_vertices, "k": k}
                    record.update(method=method, failed=failures[method])
                    file.write(json.dumps(record) + "\n")
                    continue
                record = {
                    "source": source,
                    "n_vertices": mesh.n_vertices,
                    "k": k,
                    "method": method,
                    "seconds": seconds[method],
                    "median": float(np.median(seconds[method])),
                    "solve_mb": float(np.max(rise[method])),
                    "load": os.getloadavg()[0],
                }
                if reference is not None and "lapy" not in failures:
                    record["vs_lapy"] = _relative_difference(values[method], reference)
                file.write(json.dumps(record) + "\n")


def _records(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


#: The size from which ``auto`` is the block method, for the table: `BLOCK_MIN_DOFS` unless
#: ``--block-min-dofs`` asks the table about another threshold.
_THRESHOLD: list[int] = []


def _auto_method(n_vertices: int, k: int) -> str:
    """The iterative path ``solver="auto"`` takes for a closed fem_linear mesh (n_dofs = n)."""
    from nodalgraph.eigen import BLOCK_MIN_DOFS

    threshold = _THRESHOLD[0] if _THRESHOLD else BLOCK_MIN_DOFS
    return "block" if n_vertices >= threshold else "arpack"


def table(path: Path) -> str:
    """The table of a sweep file: per band and total, then the icospheres."""
    records = _records(path)
    by_key = {(r["source"], r["k"], r["method"]): r for r in records}
    ks = sorted({r["k"] for r in records})
    names = ["auto", "block", "arpack", "lapy"]
    lines = []
    header = (
        f"{'k':>4} {'band':<8} {'meshes':>6} "
        + " ".join(f"{n + ' s':>10}" for n in names)
        + "  "
        + " ".join(f"{n + '/lapy':>11}" for n in names[:3])
        + f" {'auto/best':>9} {'max dl/l':>9}"
    )
    lines += [header, "-" * len(header)]
    for k in ks:
        sources = sorted(
            {r["source"] for r in records if r["k"] == k and not r["source"].startswith("ico")}
        )
        complete = [
            s for s in sources if all("median" in by_key.get((s, k, m), {}) for m in names[1:])
        ]
        rows = [(low, high, label) for low, high, label in BANDS] + [(0, None, "total")]
        for low, high, label in rows:
            chosen = [
                s
                for s in complete
                if by_key[(s, k, "lapy")]["n_vertices"] >= low
                and (high is None or by_key[(s, k, "lapy")]["n_vertices"] < high)
            ]
            if not chosen:
                continue
            lines.append(_row(k, label, chosen, by_key))
    lines.append("")
    lines.append(
        f"{'mesh':<8} {'vertices':>9} {'k':>4} "
        + " ".join(f"{n + ' s':>10}" for n in names)
        + " "
        + " ".join(f"{n + ' MB':>9}" for n in names[1:])
        + f" {'max dl/l':>9}"
    )
    icospheres = sorted(
        {(r["n_vertices"], r["source"], r["k"]) for r in records if r["source"].startswith("ico")}
    )
    for n_vertices, source, k in icospheres:
        cells, memory = [], []
        for method in names:
            record = by_key.get((source, k, method))
            if record is None:
                cells.append(f"{'-':>10}")
            elif "failed" in record:
                cells.append(f"{'failed':>10}")
            else:
                cells.append(f"{record['median']:>10.3f}")
            if method != "auto":
                mb = record.get("solve_mb") if record else None
                memory.append(f"{mb:>9.0f}" if mb is not None else f"{'-':>9}")
        differences = [
            by_key[(source, k, m)]["vs_lapy"]
            for m in ("auto", "block", "arpack")
            if "vs_lapy" in by_key.get((source, k, m), {})
        ]
        difference = f"{max(differences):>9.1e}" if differences else f"{'-':>9}"
        lines.append(
            f"{source:<8} {n_vertices:>9,} {k:>4} "
            + " ".join(cells)
            + " "
            + " ".join(memory)
            + f" {difference}"
        )
    loads = [r["load"] for r in records if "load" in r]
    if loads:
        lines.append(
            f"\n{len(records)} records; load average during the run {min(loads):.1f} to "
            f"{max(loads):.1f} (median {np.median(loads):.1f}) on {os.cpu_count()} cores"
        )
    return "\n".join(lines)


def _row(k, label, sources, by_key) -> str:
    totals = {m: sum(by_key[(s, k, m)]["median"] for s in sources) for m in ("block", "arpack")}
    totals["lapy"] = sum(by_key[(s, k, "lapy")]["median"] for s in sources)
    totals["auto"] = sum(
        by_key[(s, k, _auto_method(by_key[(s, k, "lapy")]["n_vertices"], k))]["median"]
        for s in sources
    )
    best = min(totals["block"], totals["arpack"])
    difference = max(
        by_key[(s, k, m)].get("vs_lapy", 0.0) for s in sources for m in ("block", "arpack")
    )
    return (
        f"{k:>4} {label:<8} {len(sources):>6} "
        + " ".join(f"{totals[m]:>10.2f}" for m in ("auto", "block", "arpack", "lapy"))
        + "  "
        + " ".join(f"{totals[m] / totals['lapy']:>11.3f}" for m in ("auto", "block", "arpack"))
        + f" {totals['auto'] / best:>9.3f} {difference:>9.1e}"
    )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--meshes", default=str(_default_meshes()), help="folder of mesh files ('' for none)"
    )
    parser.add_argument("--icospheres", default="2,3,4,5,6,7", help="subdivisions ('' for none)")
    parser.add_argument("--k", default="50,100", help="comma-separated numbers of eigenpairs")
    parser.add_argument("--methods", default="block,arpack,lapy", help="for the collection")
    parser.add_argument("--icosphere-methods", default="auto,block,arpack,lapy")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--every", type=int, default=1, help="every n-th mesh only (pilots)")
    parser.add_argument(
        "--shard", default="1/1", help="i/n: the i-th of n interleaved parts (one per core)"
    )
    parser.add_argument("--out", type=Path, help="JSON lines file to append to")
    parser.add_argument("--table", type=Path, help="print the table of a sweep file and stop")
    parser.add_argument(
        "--block-min-dofs", type=int, help="with --table: the auto threshold to evaluate"
    )
    args = parser.parse_args(argv)
    if args.block_min_dofs is not None:
        _THRESHOLD.append(args.block_min_dofs)
    if args.table:
        print(table(args.table))
        return
    if args.out is None:
        parser.error("--out is required (or --table)")
    methods = args.methods.split(",")
    icosphere_methods = args.icosphere_methods.split(",")
    unknown = sorted(set(methods + icosphere_methods) - set(METHODS))
    if unknown:
        parser.error(f"unknown methods {unknown}; choose from {', '.join(METHODS)}")
    if args.repeats < 1 or args.every < 1:
        parser.error("--repeats and --every must be at least 1")
    try:
        shard, shards = (int(part) for part in args.shard.split("/"))
    except ValueError:
        parser.error(f"--shard must be i/n, got {args.shard!r}")
    if not 1 <= shard <= shards:
        parser.error(f"--shard must be i/n with 1 <= i <= n, got {args.shard!r}")
    ks = [int(k) for k in args.k.split(",")]
    folder = Path(args.meshes) if args.meshes else None
    if folder is not None and not folder.is_dir():
        parser.error(f"--meshes: {folder} is not a folder")
    files = sorted(str(p) for p in folder.iterdir() if p.is_file()) if folder else []
    files = files[:: args.every]
    # Every fourth file first, then the ones between: a stopped run holds an even sample.
    files = [name for offset in range(4) for name in files[offset::4]]
    sources = files + [f"ico{int(s)}" for s in args.icospheres.split(",") if s.strip()]
    sources = sources[shard - 1 :: shards]
    done = {(r["source"], r["k"], r["method"]) for r in _records(args.out)}
    print(f"# {len(sources)} meshes, k={ks}, {methods}, {args.repeats} rounds -> {args.out}")
    for index, source in enumerate(sources):
        start = time.perf_counter()
        chosen = icosphere_methods if source.startswith("ico") else methods
        measure(source, chosen, ks, args.repeats, done, args.out)
        print(
            f"{index + 1}/{len(sources)} {Path(source).name} {time.perf_counter() - start:.1f} s, "
            f"load {os.getloadavg()[0]:.1f}",
            flush=True,
        )
    print(table(args.out))


if __name__ == "__main__":
    main()
