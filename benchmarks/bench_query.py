"""Queries: latency against a real index, and exact against approximate search at 100,000.

One command (BLAS on one thread, as in the other benchmarks)::

    python benchmarks/bench_query.py INDEX [--workdir DIR] [--n 100000] [--queries 50]
        [--repeats 3] [--parts dev,synthetic] [--synthetic-kinds shape_dna,nodal_graph,...]

``INDEX`` is read only: it is copied (SQLite's backup, so a WAL file is included) into
``--workdir``, where the approximate index is kept beside the copy.

``dev``
    Every kind the index holds, and its stored fusion: the time to load a `retrieval.Searcher`,
    the latency of one query with its descriptor already computed (``search(descriptor)``, every
    model in turn, k=10), median of ``--repeats`` runs; the peer, scikit-learn's
    ``NearestNeighbors`` (brute force, the same metric where scikit-learn has it: Euclidean
    ``shape_dna``, L1 ``nodal_*``/``critical_counts`` on the same features), in the same run;
    the approximate search's recall@10 against the exact one (every model by id, itself left
    out) and its latency, at the default number of candidates and at fewer.
``synthetic``
    A collection of ``--n`` descriptors: every stored descriptor of the index repeated with
    noise (``n / n_models`` copies each; each number plus a Gaussian of 0.25 times that
    number's standard deviation over the index, kept within the index's range of it), built
    in memory with `retrieval.Searcher.from_descriptors`; ``--queries`` other noisy copies as
    queries. Exact and approximate latency (median of ``--repeats`` runs), recall@10 of the
    approximate search for several numbers of candidates, the approximate index's build time,
    the resident memory the exact searcher adds (its features) and the approximate one (its
    features and the HNSW graph); the scikit-learn peer as above.

Figures and the command that made them: `benchmarks/README.md`, "Queries".
"""

from __future__ import annotations

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import resource  # noqa: E402
import sqlite3  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import nodalgraph as ng  # noqa: E402
import retrieval  # noqa: E402

K = 10
#: The noise of the synthetic copies, in standard deviations of each number over the index.
NOISE = 0.25
#: Candidates the synthetic part measures recall and latency at.
CANDIDATES = (10, 25, 50, 100, 200, 400)
#: Fewer candidates than the default, on the 200 models of the dev index.
DEV_CANDIDATES = (11, 25, 50)
SKLEARN_METRICS = {
    "shape_dna": "euclidean",
    "nodal_graph": "manhattan",
    "nodal_counts": "manhattan",
    "critical_counts": "manhattan",
}


def copy_index(source: Path, workdir: Path) -> Path:
    """A consistent copy of `source` (opened read-only) in `workdir`."""
    workdir.mkdir(parents=True, exist_ok=True)
    target = workdir / source.name
    for stale in (target, Path(str(target) + "-wal"), Path(str(target) + "-shm")):
        stale.unlink(missing_ok=True)
    reader = sqlite3.connect(f"file:{source}?mode=ro", uri=True)
    writer = sqlite3.connect(target)
    try:
        reader.backup(writer)
    finally:
        writer.close()
        reader.close()
    return target


def median_per_query(run, n_queries: int, repeats: int) -> float:
    """The median over `repeats` runs of one run's time per query, in milliseconds."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append((time.perf_counter() - start) / n_queries * 1e3)
    return statistics.median(times)


def recall(approximate, exact) -> float:
    """Mean share of the exact top-k found by the approximate search."""
    shares = [
        len(set(a.model_ids.tolist()) & set(e.model_ids.tolist())) / len(e.hits)
        for a, e in zip(approximate, exact, strict=True)
    ]
    return float(np.mean(shares))


def features_of(descriptors, kind: str) -> np.ndarray:
    """The features scikit-learn's peer searches: those the searcher computes."""
    name = ng.DISTANCE_ARRAYS[kind]
    stacked = np.array([d.arrays[name].ravel() for d in descriptors])
    return ng.distance_features(kind, descriptors[0].parameters, stacked)


def sklearn_latency(features: np.ndarray, queries: np.ndarray, kind: str, repeats: int):
    """(load seconds, ms per query) of NearestNeighbors, or None without a matching metric."""
    from sklearn.neighbors import NearestNeighbors

    if kind not in SKLEARN_METRICS:
        return None
    start = time.perf_counter()
    peer = NearestNeighbors(n_neighbors=K + 1, algorithm="brute", metric=SKLEARN_METRICS[kind])
    peer.fit(features)
    load = time.perf_counter() - start

    def run():
        for row in queries:
            peer.kneighbors(row[None])

    return load, median_per_query(run, len(queries), repeats)


def kinds_of(index: retrieval.Index) -> list[str]:
    held = {item.kind for item in index.parameter_sets() if item.active}
    return [kind for kind in ng.DESCRIPTOR_KINDS if kind in held]


def part_dev(path: Path, repeats: int) -> None:
    print(f"\n## dev: {path}")
    print(
        f"{'kind':<16} {'n':>4} {'load s':>7} {'exact ms':>9} {'sklearn ms':>11} "
        f"{'ann build s':>12} {'ann ms':>7} {'recall@10':>9}  recall@10 at "
        + ", ".join(f"C={count}" for count in DEV_CANDIDATES)
    )
    with retrieval.Index(path) as index:
        for kind in kinds_of(index):
            ids, descriptors = index.descriptors(kind)
            start = time.perf_counter()
            searcher = retrieval.Searcher(index, kind)
            load = time.perf_counter() - start
            exact_ms = median_per_query(
                lambda s=searcher, d=descriptors: [s.search(x, K) for x in d],
                len(descriptors),
                repeats,
            )
            exact = [searcher.search(int(i), K) for i in ids]
            peer = "-"
            if kind != "fusion":
                features = features_of(descriptors, kind)
                measured = sklearn_latency(features, features, kind, repeats)
                peer = "-" if measured is None else f"{measured[1]:.3f}"
            ann_dir = Path(str(path) + ".ann")
            for file in ann_dir.glob("*") if ann_dir.exists() else ():
                file.unlink()
            start = time.perf_counter()
            ann = retrieval.Searcher(index, kind, approximate=True)
            build = time.perf_counter() - start
            ann_ms = median_per_query(
                lambda s=ann, d=descriptors: [s.search(x, K) for x in d], len(descriptors), repeats
            )
            found = [ann.search(int(i), K) for i in ids]
            fewer = [
                recall([ann.search(int(i), K, candidates=count) for i in ids], exact)
                for count in DEV_CANDIDATES
            ]
            print(
                f"{kind:<16} {len(ids):>4} {load:>7.3f} {exact_ms:>9.3f} {peer:>11} "
                f"{build:>12.2f} {ann_ms:>7.3f} {recall(found, exact):>9.3f}  "
                + ", ".join(f"{value:.3f}" for value in fewer)
            )


def noisy(descriptors, copies: int, seed: int) -> list:
    """`copies` descriptors near each of `descriptors`, model after model: each number plus
    Gaussian noise of `NOISE` times its standard deviation over `descriptors`, clipped to its
    range over them (histogram shares stay >= 0)."""
    rng = np.random.default_rng(seed)
    parts = [d.members if d.kind == "fusion" else (d,) for d in descriptors]
    spread = []
    for m in range(len(parts[0])):
        arrays = {}
        for name in parts[0][m].arrays:
            stacked = np.stack([p[m].arrays[name] for p in parts])
            arrays[name] = (stacked.std(axis=0), stacked.min(axis=0), stacked.max(axis=0))
        spread.append(arrays)
    made = []
    for base, members in zip(descriptors, parts, strict=True):
        jittered = [
            {
                name: np.clip(
                    array + NOISE * std * rng.standard_normal((copies, *array.shape)), low, high
                )
                for (name, array), (std, low, high) in zip(
                    member.arrays.items(), arrays.values(), strict=True
                )
            }
            for member, arrays in zip(members, spread, strict=True)
        ]
        for copy in range(copies):
            made_members = tuple(
                ng.Descriptor(
                    member.kind,
                    member.parameters,
                    {name: values[copy] for name, values in arrays.items()},
                    member.version,
                )
                for member, arrays in zip(members, jittered, strict=True)
            )
            if base.kind == "fusion":
                made.append(
                    ng.Descriptor("fusion", base.parameters, {}, base.version, made_members)
                )
            else:
                made.append(made_members[0])
    return made


def part_synthetic(path: Path, n: int, n_queries: int, repeats: int, kinds) -> None:
    print(f"\n## synthetic: {n} descriptors from {path}, {n_queries} queries, noise {NOISE}")
    with retrieval.Index(path) as index:
        stored = {kind: index.descriptors(kind)[1] for kind in kinds}
    for kind in kinds:
        descriptors = stored[kind]
        start = time.perf_counter()
        collection = noisy(descriptors, -(-n // len(descriptors)), seed=0)[:n]
        made = time.perf_counter() - start
        before = resident_mib()
        start = time.perf_counter()
        exact = retrieval.Searcher.from_descriptors(collection)
        load = time.perf_counter() - start
        held = resident_mib() - before
        queries = noisy(descriptors, 1, seed=1)
        queries = [queries[i] for i in np.linspace(0, len(queries) - 1, n_queries).astype(int)]
        exact_ms = median_per_query(
            lambda s=exact, q=queries: [s.search(x, K) for x in q], len(queries), repeats
        )
        truth = [exact.search(x, K) for x in queries]
        peer = "-"
        if kind != "fusion":
            features = np.vstack(
                [features_of(collection[i : i + 10_000], kind) for i in range(0, n, 10_000)]
            )
            measured = sklearn_latency(features, features_of(queries, kind), kind, repeats)
            peer = "-" if measured is None else f"{measured[1]:.2f}"
            del features
        parts = queries[0].members if kind == "fusion" else (queries[0],)
        width = sum(part.arrays[ng.DISTANCE_ARRAYS[part.kind]].size for part in parts)
        print(
            f"\n{kind}: {len(exact)} descriptors of {width} numbers (made in {made:.0f} s); "
            f"from_descriptors {load:.1f} s (+{held:.0f} MiB resident); exact {exact_ms:.2f} "
            f"ms/query; sklearn brute {peer} ms/query"
        )
        before = resident_mib()
        start = time.perf_counter()
        approximate = retrieval.Searcher.from_descriptors(collection, approximate=True)
        build = time.perf_counter() - start - load
        grown = resident_mib() - before
        print(
            f"  approximate: HNSW build {build:.1f} s beyond from_descriptors; resident memory "
            f"+{grown:.0f} MiB (its features and the graph)"
        )
        print(f"  {'candidates':>10} {'ms/query':>9} {'recall@10':>9}")
        for count in CANDIDATES:
            ms = median_per_query(
                lambda s=approximate, q=queries, c=count: [s.search(x, K, candidates=c) for x in q],
                len(queries),
                repeats,
            )
            found = [approximate.search(x, K, candidates=count) for x in queries]
            print(f"  {count:>10} {ms:>9.3f} {recall(found, truth):>9.3f}", flush=True)
        del exact, approximate, collection
    usage = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10
    print(f"\npeak resident memory of the process: {usage:.0f} MiB")


def resident_mib() -> float:
    """The process's resident memory now (Linux), in MiB."""
    pages = int(Path("/proc/self/statm").read_text().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("index", type=Path)
    parser.add_argument("--workdir", type=Path, default=Path("/tmp/bench_query"))
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--queries", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--parts", default="dev,synthetic")
    parser.add_argument(
        "--synthetic-kinds",
        default="shape_dna,nodal_graph,hks,fusion",
        help="kinds of the synthetic part (each costs an HNSW build of --n rows)",
    )
    arguments = parser.parse_args()
    path = copy_index(arguments.index, arguments.workdir)
    print(f"nodalgraph {ng.__version__}; index copied to {path}; k={K}")
    parts = arguments.parts.split(",")
    if "dev" in parts:
        part_dev(path, arguments.repeats)
    if "synthetic" in parts:
        kinds = arguments.synthetic_kinds.split(",")
        part_synthetic(path, arguments.n, arguments.queries, arguments.repeats, kinds)


if __name__ == "__main__":
    main()
