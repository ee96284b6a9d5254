"""Descriptors: time from file to descriptor, a whole collection, and retrieval quality.

Three parts, one command each (BLAS on one thread, as in the other benchmarks)::

    # file -> descriptor for one mesh, every kind and the default fusion, median of 5 runs, peak
    # memory of each run (a fresh process per run); LaPy's ShapeDNA in the same run as the peer
    python benchmarks/bench_descriptors.py time MESH [--repeats 5] [--max-vertices N]

    # describe a collection (labels.csv with model_id,file,class_name) with every kind, from one
    # spectrum per model, in N processes; one JSON line per model, resumable
    python benchmarks/bench_descriptors.py collection LABELS.csv --out D.jsonl [--jobs 2]
        [--max-vertices N]

    # retrieval quality of every kind and of fusions, overall, per class and on each half of
    # every class (the first and the last half of its models by id)
    python benchmarks/bench_descriptors.py evaluate D.jsonl [--per-class] [--mutual-proximity]

Figures and the commands that made them: `benchmarks/README.md`, "Descriptors".
"""

from __future__ import annotations

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import csv  # noqa: E402
import json  # noqa: E402
import multiprocessing  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

KINDS = ("nodal_graph", "shape_dna", "hks", "wks", "nodal_counts", "critical_counts")


def _stage(max_vertices) -> dict:
    """The describe keyword for --max-vertices: absent = the library's default, "none" = None."""
    if max_vertices is None:
        return {}
    return {"max_vertices": None if max_vertices == "none" else int(max_vertices)}


def _describe_all(path: str, max_vertices):
    """Every kind of one mesh from one spectrum, as the `collection` part does."""
    import nodalgraph as ng

    mesh = ng.load_mesh(path)
    fused = ng.describe(mesh, "fusion", kinds=KINDS, **_stage(max_vertices))
    return mesh, fused


def _one_run(part: str, path: str, max_vertices) -> dict:
    """One timed run, in this (fresh) process: wall time and peak resident memory."""
    import nodalgraph as ng

    if part == "lapy":
        from lapy import Solver, TriaMesh
    start = time.perf_counter()
    if part == "lapy":
        mesh = ng.load_mesh(path)
        solver = Solver(TriaMesh(np.array(mesh.vertices), np.array(mesh.faces)), lump=False)
        solver.eigs(k=51)
    elif part == "fusion":
        ng.describe(ng.load_mesh(path), "fusion", **_stage(max_vertices))
    elif part == "all_kinds":
        _describe_all(path, max_vertices)
    else:
        ng.describe(ng.load_mesh(path), part, **_stage(max_vertices))
    seconds = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"part": part, "seconds": seconds, "peak_mb": peak}


def time_command(args) -> None:
    parts = [*KINDS, "fusion", "all_kinds"]
    try:
        import lapy  # noqa: F401

        parts.append("lapy")
    except ImportError:
        print("(lapy not installed: no peer timing)", file=sys.stderr)
    runs = {part: [] for part in parts}
    for _ in range(args.repeats):
        for part in parts:  # interleaved, so that a change of load hits every part alike
            command = [sys.executable, __file__, "_run", part, args.mesh]
            if args.max_vertices is not None:
                command += ["--max-vertices", args.max_vertices]
            output = subprocess.run(command, capture_output=True, text=True, check=True)
            runs[part].append(json.loads(output.stdout.splitlines()[-1]))
    import nodalgraph as ng

    mesh = ng.load_mesh(args.mesh)
    limit = "the library's default" if args.max_vertices is None else args.max_vertices
    print(
        f"{args.mesh}: {mesh.n_vertices} vertices, max_vertices: {limit}, {args.repeats} runs, "
        "one process each (file reading included, imports not)"
    )
    print("| part | median s | min s | peak MB |\n|---|---:|---:|---:|")
    for part, values in runs.items():
        seconds = [value["seconds"] for value in values]
        peak = max(value["peak_mb"] for value in values)
        print(f"| {part} | {statistics.median(seconds):.2f} | {min(seconds):.2f} | {peak:.0f} |")


def _collection_worker(item):
    model_id, path, label, max_vertices = item
    start = time.perf_counter()
    try:
        mesh, fused = _describe_all(path, max_vertices)
    except Exception as error:  # a benchmark records the failure and goes on
        return {"model_id": model_id, "label": label, "error": repr(error)}
    return {
        "model_id": model_id,
        "label": label,
        "n_vertices": mesh.n_vertices,
        "seconds": time.perf_counter() - start,
        "descriptor": fused.to_dict(),
    }


def collection_command(args) -> None:
    labels = Path(args.labels)
    with labels.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    out = Path(args.out)
    done = set()
    if out.exists():
        done = {json.loads(line)["model_id"] for line in out.read_text().splitlines() if line}
    items = [
        (row["model_id"], str(labels.parent / row["file"]), row["class_name"], args.max_vertices)
        for row in rows
        if row["model_id"] not in done
    ]
    start = time.perf_counter()
    with multiprocessing.get_context("spawn").Pool(args.jobs) as pool, out.open("a") as sink:
        for result in pool.imap_unordered(_collection_worker, items):
            sink.write(json.dumps(result) + "\n")
            sink.flush()
    wall = time.perf_counter() - start
    print(
        f"{len(items)} models described in {wall:.1f} s with {args.jobs} processes "
        f"({len(done)} were done before)"
    )


def evaluate_command(args) -> None:
    import nodalgraph as ng
    import retrieval
    from nodalgraph.descriptors import REFERENCE_MEDIANS

    records = [json.loads(line) for line in Path(args.jsonl).read_text().splitlines() if line]
    failed = [record for record in records if "error" in record]
    records = sorted(
        (record for record in records if "error" not in record),
        key=lambda record: int(record["model_id"]),
    )
    labels = np.array([record["label"] for record in records])
    fused = [ng.Descriptor.from_dict(record["descriptor"]) for record in records]
    kinds = list(fused[0].parameters["kinds"])
    distances = {}
    for position, kind in enumerate(kinds):
        members = [descriptor.members[position] for descriptor in fused]
        distances[kind] = ng.descriptor_distances(members)
    scaled = {kind: distances[kind] / REFERENCE_MEDIANS[kind] for kind in kinds}
    spectral = scaled["shape_dna"] + scaled["hks"] + scaled["wks"]
    table = dict(distances)
    table["fusion shape_dna+hks+wks"] = spectral
    table["fusion (default) 3 nodal_graph+shape_dna+hks+wks"] = 3 * scaled["nodal_graph"] + spectral
    table["fusion nodal_graph+shape_dna+hks+wks"] = scaled["nodal_graph"] + spectral
    if args.mutual_proximity:
        # Each matrix and its mutual proximity; on a half, computed on that half's own matrix
        # (the spread of each model is over the collection it is ranked in).
        table = {
            name: matrix
            for plain, matrix in table.items()
            for name, matrix in ((plain, matrix), (f"{plain} +mp", ("mp", matrix)))
        }
    # Halves: the first and the last half of each class's models, by id.
    order = {}
    halves = np.zeros(len(records), dtype=bool)
    for position, label in enumerate(labels):
        order[label] = order.get(label, 0) + 1
        halves[position] = order[label] > np.sum(labels == label) / 2
    print(f"{len(records)} models, {len(set(labels))} classes, {len(failed)} failed")
    print(
        "| descriptor | NN | FT | ST | E | DCG | mAP | FT first half | FT second half "
        "| DCG first half | DCG second half |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")

    def ranked(matrix, index=None):
        mp = isinstance(matrix, tuple)
        matrix = matrix[1] if mp else matrix
        if index is not None:
            matrix = matrix[np.ix_(index, index)]
        return retrieval.mutual_proximity(matrix) if mp else matrix

    for name, matrix in table.items():
        overall = retrieval.retrieval_measures(ranked(matrix), labels).overall
        parts = []
        for half in (~halves, halves):
            index = np.flatnonzero(half)
            parts.append(retrieval.retrieval_measures(ranked(matrix, index), labels[index]).overall)
        print(
            f"| {name} | {overall.nearest_neighbor:.3f} | {overall.first_tier:.3f} | "
            f"{overall.second_tier:.3f} | {overall.e_measure:.3f} | {overall.dcg:.3f} | "
            f"{overall.mean_average_precision:.3f} | {parts[0].first_tier:.3f} | "
            f"{parts[1].first_tier:.3f} | {parts[0].dcg:.3f} | {parts[1].dcg:.3f} |"
        )
    if args.per_class:
        names = list(table)
        print("\nFirst tier per class:\n")
        print("| class | " + " | ".join(names) + " |")
        print("|---|" + "---:|" * len(names))
        results = {
            name: retrieval.retrieval_measures(ranked(table[name]), labels) for name in names
        }
        for label in sorted(set(labels)):
            cells = " | ".join(f"{results[name].per_class[label].first_tier:.2f}" for name in names)
            print(f"| {label} | {cells} |")
    seconds = [record["seconds"] for record in records]
    print(
        f"\ndescribe time per model (every kind): median {np.median(seconds):.2f} s, "
        f"total {np.sum(seconds):.0f} s"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    timing = commands.add_parser("time", help="file -> descriptor for one mesh")
    timing.add_argument("mesh")
    timing.add_argument("--repeats", type=int, default=5)
    timing.add_argument("--max-vertices", default=None, help="N, or none (default: the library's)")
    run = commands.add_parser("_run")
    run.add_argument("part")
    run.add_argument("mesh")
    run.add_argument("--max-vertices", default=None, help="N, or none (default: the library's)")
    collection = commands.add_parser("collection", help="describe a labelled collection")
    collection.add_argument("labels")
    collection.add_argument("--out", required=True)
    collection.add_argument("--jobs", type=int, default=2)
    collection.add_argument(
        "--max-vertices", default=None, help="N, or none (default: the library's)"
    )
    evaluate = commands.add_parser("evaluate", help="retrieval quality of a collection run")
    evaluate.add_argument("jsonl")
    evaluate.add_argument("--per-class", action="store_true")
    evaluate.add_argument(
        "--mutual-proximity", action="store_true", help="also each kind and fusion +mp"
    )
    args = parser.parse_args()
    if args.command == "time":
        time_command(args)
    elif args.command == "_run":
        print(json.dumps(_one_run(args.part, args.mesh, args.max_vertices)))
    elif args.command == "collection":
        collection_command(args)
    else:
        evaluate_command(args)


if __name__ == "__main__":
    main()
