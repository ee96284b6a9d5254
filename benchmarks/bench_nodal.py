"""Speed of nodal sets and nodal domains: 50 eigenfunctions on meshes of ~10K, 100K and 1M faces.

Run ``python benchmarks/bench_nodal.py`` (``--quick`` for a smoke run). BLAS is pinned to one
thread. The meshes are the Stanford bunny (6,966 faces) split by `ng.subdivide` into n^2
similar triangles (n = 1, 4, 12: 7.0K, 111K, 1.0M faces). The functions are the fem_linear
eigenfunctions 2..51 of the bunny, interpolated linearly onto the lattice points of the split
mesh: real nodal patterns, whose nodal lines cross n times as many edges on the finer meshes.

Timed per eigenfunction (median over the runs of the mean over the 50 functions):

- ``nodal_set``: `ng.nodal_set` (crossings, segments, lengths; polylines are lazy, not timed).
- ``nodal_domains``: `ng.nodal_domains` (the nodal set too, labels, exact areas and centroids,
  extremes, boundary lengths and loops, Euler characteristics, adjacency and point contacts).
- the peer, in the same run: the usual face-level labelling, as trimesh does it: the sign of
  each face (the mean of its corner values), then the connected components of the same-sign
  face adjacency (`trimesh.graph.connected_components`, scipy engine). It rounds domains to
  whole faces and gives neither areas nor nodal lines; its face adjacency is built once per
  mesh, outside the timing, as our topology is.

The first call on each mesh, which pays the per-mesh set-up (topology and vertex patches, once
per mesh, shared by all functions), is reported separately ("first call s"). Peak memory:
tracemalloc's peak during one `nodal_domains` call (NumPy reports its allocations to
tracemalloc), on top of what the mesh and its topology hold.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import nodalgraph as ng  # noqa: E402
from nodalgraph.refine import lattice_nodes, local_lattice  # noqa: E402


def _shared_root() -> Path:
    """NODALGRAPH_SHARED, else ../shared beside the checkout, else /work/shared (as the tests)."""
    if "NODALGRAPH_SHARED" in os.environ:
        return Path(os.environ["NODALGRAPH_SHARED"])
    beside = Path(__file__).resolve().parents[2] / "shared"
    return beside if beside.exists() else Path("/work/shared")


BUNNY = _shared_root() / "data" / "models" / "closed" / "bunny.off"


def _interpolator(base: ng.Mesh, n: int):
    """Values at the lattice points of degree n from vertex values of `base` (exactly linear)."""
    positions, element_nodes = lattice_nodes(base, n)
    weights = local_lattice(n) / n
    n_nodes = positions.shape[0]

    def interpolate(values):
        out = np.empty(n_nodes)
        out[element_nodes] = np.einsum("rc,fc->fr", weights, values[base.faces])
        return out

    return interpolate


def _peer(trimesh_mesh, adjacency):
    import trimesh

    def label(_mesh, *, values):
        face_sign = np.sign(values[trimesh_mesh.faces].sum(axis=1))
        keep = face_sign[adjacency[:, 0]] == face_sign[adjacency[:, 1]]
        components = trimesh.graph.connected_components(
            adjacency[keep], nodes=np.arange(len(trimesh_mesh.faces)), engine="scipy"
        )
        return len(components)

    return label


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--functions", type=int, default=50)
    parser.add_argument("--splits", type=int, nargs="+", default=[1, 4, 12])
    parser.add_argument("--quick", action="store_true", help="2 runs, 5 functions, n = 1, 2")
    args = parser.parse_args(argv)
    if args.quick:
        args.runs, args.functions, args.splits = 2, 5, [1, 2]
    base = ng.load_mesh(BUNNY)
    spectrum = ng.eigensolve(ng.laplacian(base, "fem_linear"), k=args.functions + 1)
    eigenfunctions = spectrum.eigenvectors[:, 1:]
    print(
        f"bunny: {base.n_faces} faces; fem_linear eigenfunctions 2..{args.functions + 1}; "
        f"{args.runs} runs; OMP/OpenBLAS threads {os.environ['OPENBLAS_NUM_THREADS']}"
    )
    header = (
        f"{'faces':>9} {'vertices':>9} {'first call s':>12} {'crossed':>8} "
        f"{'nodal_set ms':>13} {'nodal_domains ms':>17} {'peer ms':>9} "
        f"{'domains ms/1M faces':>20} {'peak MB':>8}"
    )
    print(header)
    for n in args.splits:
        mesh = ng.subdivide(base, n)
        interpolate = _interpolator(base, n)
        functions = [interpolate(eigenfunctions[:, j]) for j in range(args.functions)]
        # The first call pays the per-mesh set-up (the mesh's topology and the vertex patches,
        # shared by every later function on the mesh).
        started = time.perf_counter()
        ng.nodal_domains(mesh, values=functions[0])
        setup = time.perf_counter() - started
        trimesh_mesh = mesh.to_trimesh()
        peer = _peer(trimesh_mesh, np.asarray(trimesh_mesh.face_adjacency))
        calls = ((ng.nodal_set, []), (ng.nodal_domains, []), (peer, []))
        for _ in range(args.runs):
            for call, times in calls:
                started = time.perf_counter()
                for values in functions:
                    call(mesh, values=values)
                times.append((time.perf_counter() - started) / len(functions))
        crossed = np.mean([ng.nodal_set(mesh, values=f).segments.shape[0] for f in functions])
        tracemalloc.start()
        ng.nodal_domains(mesh, values=functions[-1])
        peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
        set_times, domain_times, peer_times = (times for _, times in calls)
        domains_ms = 1e3 * np.median(domain_times)
        print(
            f"{mesh.n_faces:>9} {mesh.n_vertices:>9} {setup:>12.2f} {crossed:>8.0f} "
            f"{1e3 * np.median(set_times):>13.1f} {domains_ms:>17.1f} "
            f"{1e3 * np.median(peer_times):>9.1f} {domains_ms * 1e6 / mesh.n_faces:>20.1f} "
            f"{peak:>8.1f}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
