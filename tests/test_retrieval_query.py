"""Queries of a retrieval index: exact distances, every way to give a query, the order, the
results as values and JSON, the approximate search and its persisted index, bad input."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import nodalgraph as ng
import retrieval
from nodalgraph.descriptors import REFERENCE_MEDIANS
from retrieval.parameters import plain_value
from retrieval.query import ANN_KEPT

#: Small parameters, so that a model takes a fraction of a second; the stored fusion has other
#: weights than the default, and members of other parameters than the separate kinds.
KINDS = {
    "shape_dna": {"n_eigenvalues": 10},
    "hks": {"k": 20, "n_times": 4, "n_bins": 8},
    "nodal_graph": {"k": 20, "bands": 4},
    "fusion": {"kinds": ["shape_dna", "hks"], "weights": [1.0, 2.0]},
}
SINGLE = ("shape_dna", "hks", "nodal_graph")
#: A fusion made at query time, of the separate kinds.
WEIGHTS = {"shape_dna": 1.0, "nodal_graph": 2.5, "hks": 0.5}
#: The relative rounding a vectorised distance may differ by (the issue's bound).
RELATIVE = 1e-12


@pytest.fixture(scope="module")
def indexed(small_collection, tmp_path_factory):
    """The index of `small_collection`; returns (index file, labels.csv)."""
    path = tmp_path_factory.mktemp("query") / "index.sqlite"
    retrieval.build_index(small_collection, path, KINDS)
    return path, small_collection


@pytest.fixture(scope="module")
def index(indexed):
    with retrieval.Index(indexed[0]) as opened:
        yield opened


def fused(descriptors: dict, weights: dict) -> list:
    """Per model, a ``fusion`` descriptor of the stored descriptors of `weights`' kinds."""
    members = [descriptors[kind] for kind in weights]
    stage = {name: members[0][0].parameters[name] for name in ("operator", "max_vertices")}
    parameters = {**stage, "kinds": tuple(weights), "weights": tuple(weights.values())}
    return [
        ng.Descriptor("fusion", parameters, {}, ng.__version__, tuple(row))
        for row in zip(*members, strict=True)
    ]


def test_distances_are_descriptor_distances_for_every_kind(index):
    stored = {kind: index.descriptors(kind) for kind in KINDS}
    ids = stored["shape_dna"][0]
    expected_kinds = {kind: [d for d in stored[kind][1]] for kind in KINDS}
    expected_kinds["weights"] = fused({kind: stored[kind][1] for kind in WEIGHTS}, WEIGHTS)
    for kind, descriptors in expected_kinds.items():
        searcher = retrieval.Searcher(index, WEIGHTS if kind == "weights" else kind)
        assert np.array_equal(searcher.model_ids, ids) and not searcher.model_ids.flags.writeable
        for member, parameters in searcher.parameters.items():
            if kind != "fusion":
                recorded = index.parameter_set(member).parameters
                assert dict(parameters) == dict(recorded) == dict(stored[member][1][0].parameters)
        for row, model_id in enumerate(ids):
            result = searcher.search(int(model_id), k=len(ids), include_query=True)
            expected = ng.descriptor_distances(descriptors[row : row + 1], descriptors)[0]
            by_id = dict(zip(result.model_ids.tolist(), result.distances, strict=True))
            assert sorted(by_id) == ids.tolist()
            got = np.array([by_id[i] for i in ids.tolist()])
            np.testing.assert_allclose(got, expected, rtol=RELATIVE, atol=0)
            assert got[row] == 0.0


def test_fusion_at_query_time_is_the_weighted_sum_of_its_kinds(index):
    ids = index.descriptors("shape_dna")[0]
    parts = {
        kind: retrieval.Searcher(index, kind).search(int(ids[0]), k=10, include_query=True)
        for kind in WEIGHTS
    }
    result = retrieval.Searcher(index, WEIGHTS).search(int(ids[0]), k=10, include_query=True)
    assert dict(result.kind) == WEIGHTS
    for hit in result.hits:
        terms = [
            weight
            * dict(zip(parts[kind].model_ids, parts[kind].distances, strict=True))[hit.model_id]
            / REFERENCE_MEDIANS[kind]
            for kind, weight in WEIGHTS.items()
        ]
        assert hit.distance == pytest.approx(sum(terms), rel=RELATIVE)
    # Doubling every weight doubles every distance, and keeps the order.
    doubled = retrieval.Searcher(index, {k: 2 * w for k, w in WEIGHTS.items()}).search(
        int(ids[0]), k=10, include_query=True
    )
    assert np.array_equal(doubled.model_ids, result.model_ids)
    np.testing.assert_allclose(doubled.distances, 2 * result.distances, rtol=RELATIVE)


def test_a_kind_held_only_by_the_stored_fusion_is_read_from_its_members(indexed, tmp_path):
    folder = tmp_path / "meshes"
    folder.mkdir()
    for name in ("torus_000.off", "ellipsoid_000.off", "capsule_000.off", "capsule_001.off"):
        shutil.copy(indexed[1].parent / "meshes" / name, folder / name)
    path = tmp_path / "index.sqlite"
    shape_dna = {"n_eigenvalues": 10}
    retrieval.build_index(folder, path, {"shape_dna": shape_dna, "fusion": {"kinds": ["wks"]}})
    with retrieval.Index(path) as index:
        ids, fusions = index.descriptors("fusion")
        wks = [fusion.members[0] for fusion in fusions]
        own = index.descriptors("shape_dna")[1]
        weights = {"shape_dna": 1.0, "wks": 3.0}
        made = fused({"shape_dna": own, "wks": wks}, weights)
        expected = {
            "wks": ng.descriptor_distances(wks[:1], wks)[0],
            "weights": ng.descriptor_distances(made[:1], made)[0],
        }
        for kind, distances in expected.items():
            searcher = retrieval.Searcher(index, weights if kind == "weights" else kind)
            assert dict(searcher.parameters["wks"]) == dict(wks[0].parameters)
            by_id = searcher.search(int(ids[0]), k=len(ids), include_query=True)
            got = dict(zip(by_id.model_ids.tolist(), by_id.distances, strict=True))
            np.testing.assert_allclose([got[i] for i in ids.tolist()], distances, rtol=RELATIVE)
            by_file = searcher.search(folder / index.model(int(ids[0])).path, k=len(ids))
            assert by_file.hits == by_id.hits
        with pytest.raises(
            retrieval.RetrievalError,
            match="holds 'hks' neither on its own nor as a member of its fusion \\(of wks\\); "
            "build it with 'hks' among its kinds",
        ):
            retrieval.Searcher(index, {"shape_dna": 1.0, "hks": 1.0})


def test_a_model_by_id_by_file_by_mesh_and_by_descriptor_give_one_result(index):
    models = index.models()
    model = models[2]
    described = index.describe(model.file)
    for kind in [*KINDS, WEIGHTS]:
        searcher = retrieval.Searcher(index, kind)
        by_id = searcher.search(model.id, k=4, include_query=True)
        results = [searcher.search(described, k=4)]
        if isinstance(kind, str):
            results.append(searcher.search(described[kind], k=4))
        if kind in ("fusion", WEIGHTS):  # describing a mesh is what costs: two kinds suffice
            by_file = searcher.search(model.file, k=4)
            by_mesh = searcher.search(ng.load_mesh(model.file), k=4)
            results += [by_file, searcher.search(str(model.file), k=4), by_mesh]
            assert (by_file.target, by_mesh.target) == (str(model.file), "mesh")
        for result in results:
            assert result.hits == by_id.hits
        assert by_id.hits[0].model_id == model.id and by_id.hits[0].distance == 0.0
        assert by_id.target == f"model {model.id} ({model.path})"


def test_a_query_mesh_is_described_with_the_kinds_the_searcher_needs_only(index, monkeypatch):
    model = index.models()[3]
    asked = []
    describe = ng.describe

    def recording(source, kind="nodal_graph", **parameters):
        asked.append(kind)
        return describe(source, kind, **parameters)

    monkeypatch.setattr(ng, "describe", recording)
    weights = {"shape_dna": 1.0, "hks": 0.5}
    for kind, needed in (("shape_dna", ["shape_dna"]), ("fusion", ["fusion"]), (weights, weights)):
        searcher = retrieval.Searcher(index, kind)
        asked.clear()
        by_file = searcher.search(model.file, k=3)
        assert sorted(asked) == sorted(needed), kind
        assert by_file.hits == searcher.search(model.id, k=3, include_query=True).hits
    # A mesh too small for the other kinds of the index (12 vertices, hks asks for 20
    # eigenpairs) is a query of shape_dna (10 eigenvalues).
    assert len(retrieval.Searcher(index, "shape_dna").search(ng.icosphere(0), k=2).hits) == 2
    # The same numbers as the index's, for a kind alone.
    described = index.describe(model.file, kinds="hks")
    ids, stored = index.descriptors("hks")
    assert list(described) == ["hks"]
    expected = stored[list(ids).index(model.id)].arrays["histograms"]
    assert np.array_equal(described["hks"].arrays["histograms"], expected)
    for kinds, match in (("wks", "did not ask for 'wks'"), ((), "at least one"), ([3], "names")):
        with pytest.raises(retrieval.RetrievalError, match=match):
            index.describe(model.file, kinds=kinds)


def test_parameters_are_compared_as_json_holds_them(index):
    value = {"times": (0.1, np.float64(1.0)), 3: [np.int64(4), {"deep": (np.bool_(True),)}]}
    assert plain_value(value) == json.loads(json.dumps(plain_value(value)))
    assert plain_value(value) == {"times": [0.1, 1.0], "3": [4, {"deep": [True]}]}
    assert type(plain_value(np.float32(0.5))) is float and plain_value("shape_dna") == "shape_dna"
    # Tuples and NumPy scalars pick the stored fusion (recorded with lists and floats), and a
    # descriptor whose parameters hold them is the searcher's own.
    picked = {"kinds": ("shape_dna", "hks"), "weights": (np.float64(1.0), np.int64(2))}
    searcher = retrieval.Searcher(index, "fusion", parameters=picked)
    stored = index.descriptors("fusion")[1][2]
    retold = ng.Descriptor(
        "fusion",
        {**stored.parameters, "kinds": ("shape_dna", "hks"), "weights": (np.float64(1.0), 2.0)},
        {},
        stored.version,
        stored.members,
    )
    assert searcher.search(retold, k=3).hits == searcher.search(stored, k=3).hits


def test_the_query_model_is_left_out_unless_asked(index):
    searcher = retrieval.Searcher(index, "nodal_graph")
    ids = searcher.model_ids.tolist()
    left_out = searcher.search(ids[0], k=100)
    kept = searcher.search(ids[0], k=100, include_query=True)
    assert left_out.model_ids.tolist() == kept.model_ids.tolist()[1:]
    assert ids[0] not in left_out.model_ids and len(left_out.hits) == len(ids) - 1
    assert [hit.rank for hit in kept.hits] == list(range(1, len(ids) + 1))
    assert np.all(np.diff(kept.distances) >= 0)
    assert searcher.search(ids[0], k=2).model_ids.tolist() == left_out.model_ids.tolist()[:2]
    labels = dict(zip(ids, index.labels(ids), strict=True))
    assert all(hit.label == labels[hit.model_id] for hit in kept.hits)


def test_ties_are_ordered_by_model_id(index):
    _, descriptors = index.descriptors("shape_dna")
    # Equal descriptors under shuffled ids: all at distance 0, ordered by id alone.
    same = [descriptors[0]] * 4 + [descriptors[3]]
    searcher = retrieval.Searcher.from_descriptors(same, [42, 7, 19, 3, 11])
    result = searcher.search(descriptors[0], k=10)
    assert result.model_ids.tolist() == [3, 7, 19, 42, 11]
    assert result.distances.tolist()[:4] == [0.0] * 4 and result.distances[4] > 0
    assert searcher.search(descriptors[0], k=2).model_ids.tolist() == [3, 7]
    # k beyond the collection returns it all; the query's own id is left out.
    assert searcher.search(19, k=99).model_ids.tolist() == [3, 7, 42, 11]
    assert result.target == "descriptor" and result.hits[0].path is None


def test_results_are_frozen_values_with_a_table_and_a_json_round_trip(index, tmp_path):
    result = retrieval.query(index, index.models()[0].id, kind=WEIGHTS, k=3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.k = 4
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.hits[0].distance = 0.0
    with pytest.raises(TypeError):
        result.kind["hks"] = 3.0
    assert not result.distances.flags.writeable and not result.model_ids.flags.writeable
    table = result.format_table().splitlines()
    assert table[0].startswith(result.target) and "exact" in table[0]
    assert table[1].split() == ["rank", "distance", "model", "label", "path"]
    for line, hit in zip(table[2:], result.hits, strict=True):
        assert line.split()[:3] == [str(hit.rank), f"{hit.distance:.6g}", str(hit.model_id)]
        assert line.endswith(hit.path)
    path = result.write_json(tmp_path / "out" / "result.json")
    data = json.loads(path.read_text())
    assert data == result.to_dict() == json.loads(json.dumps(result.to_dict()))
    assert [hit["distance"] for hit in data["hits"]] == result.distances.tolist()
    assert data["kind"] == WEIGHTS and data["approximate"] is False
    with pytest.raises(retrieval.RetrievalError, match=r"\.json"):
        result.write_json(tmp_path / "result.txt")


def test_the_table_escapes_line_breaks_of_labels_and_paths(index):
    ids, descriptors = index.descriptors("shape_dna")
    searcher = retrieval.Searcher.from_descriptors(
        descriptors,
        ids,
        paths=[f"dir\nname_{i}.off" for i in ids],
        labels=["a\tb\nc"] * len(ids),
    )
    result = searcher.search(int(ids[0]), k=3)
    table = result.format_table().splitlines()
    assert len(table) == 2 + len(result.hits)
    assert all(line.split()[3:] == ["a\\tb\\nc", f"dir\\nname_{hit.model_id}.off"]
               for line, hit in zip(table[2:], result.hits, strict=True))  # fmt: skip
    assert result.hits[0].label == "a\tb\nc"  # the values themselves are kept


def test_a_searcher_opens_an_index_file_and_closes_it(indexed):
    with retrieval.Searcher(indexed[0], "shape_dna") as searcher:
        assert len(searcher) == 6
        by_file = searcher.search(indexed[1].parent / "meshes" / "torus_000.off", k=2)
    # Closed: the descriptors stay in memory, a mesh can no longer be described.
    model_id = by_file.model_ids[0]
    assert searcher.search(model_id, k=2, include_query=True).hits == by_file.hits
    with pytest.raises(retrieval.RetrievalError, match="no open index"):
        searcher.search(indexed[1].parent / "meshes" / "torus_000.off")
    one_shot = retrieval.query(indexed[0], 1, kind="hks", k=2)
    assert one_shot.kind == "hks" and len(one_shot.hits) == 2


# ----------------------------------------------------------------------------------------------
# Approximate search


def test_approximate_search_is_the_exact_search_on_a_small_collection(index, tmp_path):
    shutil.copy(index.path, tmp_path / "index.sqlite")
    with retrieval.Index(tmp_path / "index.sqlite") as copy:
        for kind in [*KINDS, WEIGHTS]:
            exact = retrieval.Searcher(copy, kind)
            covering = retrieval.Searcher(copy, kind, approximate=True)  # candidates >= n
            fewer = retrieval.Searcher(copy, kind, approximate=True, candidates=3)
            for model_id in exact.model_ids.tolist():
                expected = exact.search(model_id, k=2)
                result = covering.search(model_id, k=2)
                assert result.approximate and result.hits == expected.hits
                # Where the embedding's metric is the distance itself (Euclidean shape_dna, L1
                # nodal_graph), the graph's 3 nearest of 6 are the exact 3 nearest.
                if kind in ("shape_dna", "nodal_graph"):
                    assert fewer.search(model_id, k=2).hits == expected.hits
    stored = sorted(path.suffix for path in (tmp_path / "index.sqlite.ann").iterdir())
    assert stored == sorted([".faiss", ".json"] * (len(KINDS) + 1))


def jittered(descriptors, n: int, seed: int) -> list:
    """`n` descriptors near the given ones: their numbers times log-normal noise."""
    rng = np.random.default_rng(seed)

    def near(base):
        arrays = {
            name: array * rng.lognormal(0.0, 0.3, array.shape)
            for name, array in base.arrays.items()
        }
        members = tuple(near(member) for member in base.members)
        return ng.Descriptor(base.kind, base.parameters, arrays, base.version, members)

    return [near(descriptors[i % len(descriptors)]) for i in range(n)]


@pytest.mark.parametrize("kind", ["hks", "nodal_graph", "fusion"])
def test_approximate_search_finds_the_exact_neighbours_of_a_larger_collection(index, kind):
    _, descriptors = index.descriptors(kind)
    collection = jittered(descriptors, 300, seed=1)
    exact = retrieval.Searcher.from_descriptors(collection)
    approximate = retrieval.Searcher.from_descriptors(collection, approximate=True, candidates=30)
    shares = []
    for target in jittered(descriptors, 12, seed=2):
        expected, found = exact.search(target, k=10), approximate.search(target, k=10)
        everyone = exact.search(target, k=300)
        distance = dict(zip(everyone.model_ids.tolist(), everyone.distances, strict=True))
        assert [hit.distance for hit in found.hits] == [distance[i] for i in found.model_ids]
        shares.append(len(set(found.model_ids) & set(expected.model_ids)) / 10)
        if kind != "fusion":
            assert found.hits == expected.hits
    # hks (Hellinger under L2) and nodal_graph (its own L1) find the ten nearest of these
    # queries among 30 candidates of 300; the fusion's embedding (its members side by side
    # under L1, here shape_dna and hks, neither an L1 kind) is looser: recall@10 0.98 here,
    # against about 0.1 for candidates drawn at random. The graph is built on one thread: the
    # same on every run.
    assert np.mean(shares) >= (1.0 if kind != "fusion" else 0.95)


def test_the_approximate_index_is_kept_rebuilt_when_stale_and_never_trusted(indexed, tmp_path):
    folder = tmp_path / "collection"
    shutil.copytree(indexed[1].parent / "meshes", folder)
    (folder / "broken.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    path = tmp_path / "index.sqlite"
    kinds = {"shape_dna": KINDS["shape_dna"]}
    retrieval.build_index(folder, path, kinds)
    ann = tmp_path / "index.sqlite.ann"

    def stored():
        return {file.name: file.stat().st_mtime_ns for file in ann.iterdir()}

    with retrieval.Index(path) as index:
        ids = {model.path: model.id for model in index.models()}
    torus, broken = ids["torus_000.off"], ids["broken.off"]
    first = retrieval.query(path, torus, kind="shape_dna", k=3, approximate=True)
    kept = stored()
    assert len(kept) == 2
    assert retrieval.query(path, torus, kind="shape_dna", k=3, approximate=True) == first
    assert stored() == kept  # read back, not rebuilt
    with pytest.raises(retrieval.RetrievalError, match="could not be described"):
        retrieval.query(path, broken, kind="shape_dna", approximate=True)
    # A new model (a copy of the torus's file): the next searcher rebuilds and finds it.
    shutil.copy(folder / "torus_000.off", folder / "zz_copy.off")
    retrieval.build_index(folder, path, kinds)
    again = retrieval.query(path, torus, kind="shape_dna", k=3, approximate=True)
    with retrieval.Index(path) as index:
        new = next(model.id for model in index.models() if model.path == "zz_copy.off")
    assert again.hits[0].model_id == new and again.hits[0].distance == 0.0
    assert stored().keys() == kept.keys() and stored() != kept
    # Tampered files are rebuilt, and give the exact search's result again.
    exact = retrieval.query(path, torus, kind="shape_dna", k=3)
    for suffix in (".faiss", ".json"):
        file = next(ann.glob(f"*{suffix}"))
        data = bytearray(file.read_bytes())
        data[len(data) // 2] ^= 0xFF
        file.write_bytes(bytes(data))
        result = retrieval.query(path, torus, kind="shape_dna", k=3, approximate=True)
        assert result.hits == exact.hits and file.read_bytes() != bytes(data)
    for file in ann.iterdir():
        file.write_text("not what it was")
    result = retrieval.query(path, torus, kind="shape_dna", k=3, approximate=True)
    assert result.hits == exact.hits
    # Searchers building one persisted index at once: whoever writes last, the files are whole
    # and agree with each other (the next searcher reads them instead of building).
    for file in ann.iterdir():
        file.unlink()
    with ThreadPoolExecutor(4) as pool:
        results = list(
            pool.map(
                lambda _: retrieval.query(path, torus, kind="shape_dna", k=3, approximate=True),
                range(4),
            )
        )
    assert all(result.hits == exact.hits for result in results)
    written = stored()
    assert len(written) == 2 and not list(ann.glob("*.part"))
    retrieval.query(path, torus, kind="shape_dna", k=3, approximate=True)
    assert stored() == written
    # A later run with other parameters: a searcher of the old set cannot describe a mesh.
    retrieval.build_index(folder, path, {"shape_dna": {"n_eigenvalues": 12}})
    old = retrieval.Searcher(path, "shape_dna", parameters={"n_eigenvalues": 10})
    assert old.search(torus, k=1).hits[0].model_id == new
    with pytest.raises(
        retrieval.RetrievalError,
        match=r"last run describes a mesh with a .shape_dna. descriptor of other parameters "
        r"\(n_eigenvalues\)",
    ):
        old.search(folder / "torus_000.off")
    old.close()


def test_the_folder_beside_an_index_keeps_the_graphs_written_last(indexed, tmp_path):
    path = tmp_path / "index.sqlite"
    shutil.copyfile(indexed[0], path)
    ann = tmp_path / "index.sqlite.ann"

    def graphs() -> dict:
        """{the hks weight of each graph kept: its sidecar}."""
        kept = {}
        for sidecar in ann.glob("*.json"):
            members = json.loads(sidecar.read_text())["key"]["spec"]["members"]
            kept[members[1][2]] = sidecar
        return kept

    def search(weight: float) -> None:
        retrieval.Searcher(path, {"shape_dna": 1.0, "hks": weight}, approximate=True).close()

    for weight in range(1, ANN_KEPT + 1):
        search(float(weight))
    ann.joinpath("notes.txt").write_text("not a graph")
    ann.joinpath("mine.faiss").write_text("not one of the searchers' names")
    # Written one second apart, the first oldest (set, not waited for).
    for weight, sidecar in graphs().items():
        for file in (sidecar, sidecar.with_suffix(".faiss")):
            os.utime(file, ns=(10**18 + int(weight) * 10**9,) * 2)
    assert sorted(graphs()) == list(range(1, ANN_KEPT + 1))
    search(2.0)  # read back: nothing written, nothing removed
    assert sorted(graphs()) == list(range(1, ANN_KEPT + 1))
    search(ANN_KEPT + 1.0)
    assert sorted(graphs()) == list(range(2, ANN_KEPT + 2))
    names = {file.name for file in ann.iterdir()}
    pairs = {sidecar.stem for sidecar in graphs().values()}
    assert names == {f"{stem}{suffix}" for stem in pairs for suffix in (".json", ".faiss")} | {
        "notes.txt",
        "mine.faiss",
    }


def test_a_crafted_graph_beside_the_index_is_rebuilt_not_used(indexed, tmp_path):
    # The sidecar's SHA-256 made to match: graphs of other vectors, of another width, of
    # another type, and a sidecar nested too deep for json are all rebuilt.
    import faiss

    path = tmp_path / "index.sqlite"
    shutil.copyfile(indexed[0], path)

    def search():
        with retrieval.Searcher(path, "shape_dna", approximate=True, candidates=2) as searcher:
            return searcher.search(1, k=2)

    before = search()
    assert before.hits == retrieval.query(path, 1, kind="shape_dna", k=2).hits
    sidecar_path = next((tmp_path / "index.sqlite.ann").glob("*.json"))
    graph_path = sidecar_path.with_suffix(".faiss")
    sidecar = json.loads(sidecar_path.read_text())
    graph = faiss.deserialize_index(np.frombuffer(graph_path.read_bytes(), dtype=np.uint8))
    n, d = graph.ntotal, graph.d
    rng = np.random.default_rng(0)
    other_vectors = faiss.IndexHNSWFlat(d, 32)
    other_vectors.add(rng.random((n, d)).astype(np.float32) * 1e6)
    other_width = faiss.IndexHNSWFlat(d + 3, 32)
    other_width.add(rng.random((n, d + 3)).astype(np.float32))
    flat = faiss.IndexFlatL2(d)
    flat.add(np.zeros((n, d), dtype=np.float32))
    for crafted in (other_vectors, other_width, flat):
        data = faiss.serialize_index(crafted).tobytes()
        graph_path.write_bytes(data)
        sidecar_path.write_text(json.dumps(dict(sidecar, sha256=hashlib.sha256(data).hexdigest())))
        assert search() == before
        assert graph_path.read_bytes() != data  # built again and kept
    sidecar_path.write_text("[" * 100_000 + "]" * 100_000)
    assert search() == before


def test_a_missing_faiss_is_a_clear_error(index, monkeypatch):
    monkeypatch.setitem(sys.modules, "faiss", None)
    with pytest.raises(retrieval.RetrievalError, match="pip install nodalgraph\\[ann\\]"):
        retrieval.Searcher(index, "shape_dna", approximate=True)
    assert len(retrieval.Searcher(index, "shape_dna").search(1).hits) == 5


# ----------------------------------------------------------------------------------------------
# Bad input


def test_bad_searchers_raise_one_retrieval_error(index, tmp_path):
    cases = [
        (("nope",), {}, "unknown descriptor kind 'nope'"),
        (("wks",), {}, "holds 'wks' neither on its own nor as a member of its fusion"),
        (({"wks": 1.0},), {}, r"fusion \(of shape_dna, hks\); build it with 'wks'"),
        ((5,), {}, "expected a descriptor kind"),
        (({},), {}, "at least one kind"),
        (({"fusion": 1.0},), {}, "kinds among"),
        (({"hks": 0.0},), {}, "weight of 'hks' must be a finite number > 0"),
        (({"hks": float("nan")},), {}, "finite number > 0"),
        (({"hks": True},), {}, "finite number > 0"),
        (({"hks": "1"},), {}, "finite number > 0"),
        (({"hks": 10**400},), {}, "finite number > 0"),
        (({"hks": 5e-324},), {}, r"'hks' must be a finite number > 0 \(a normal float"),
        (({"hks": np.float64(1e-310), "shape_dna": 1.0},), {}, "a normal float"),
        (("shape_dna",), {"parameters": {"n_eigenvalues": 99}}, "0 'shape_dna' parameter sets"),
        (("shape_dna",), {"parameters": 5}, "parameters: expected a mapping"),
        (({"hks": 1.0},), {"parameters": {"shape_dna": {}}}, "not kinds of the fusion"),
        (({"hks": 1.0},), {"parameters": {"hks": 3}}, "give None or a mapping"),
        (("shape_dna",), {"approximate": "yes"}, "approximate: expected True or False"),
        (("shape_dna",), {"candidates": 0}, "candidates: expected an integer >= 1"),
        (("shape_dna",), {"candidates": 2.5}, "candidates: expected an integer"),
    ]
    for args, keywords, match in cases:
        with pytest.raises(retrieval.RetrievalError, match=match):
            retrieval.Searcher(index, *args, **keywords)
    # The smallest normal float is a weight (only the weights' ratios change the ranking).
    tiny = retrieval.Searcher(index, {"hks": sys.float_info.min, "shape_dna": 1.0})
    assert dict(tiny.kind) == {"hks": sys.float_info.min, "shape_dna": 1.0}
    with pytest.raises(retrieval.RetrievalError, match="index: expected a retrieval.Index"):
        retrieval.Searcher(3.5, "shape_dna")
    with pytest.raises(retrieval.RetrievalError, match="missing.sqlite"):
        retrieval.Searcher(tmp_path / "missing.sqlite", "shape_dna")


def test_bad_queries_raise_one_retrieval_error(index, tmp_path):
    searcher = retrieval.Searcher(index, "shape_dna")
    fusion = retrieval.Searcher(index, "fusion")
    huge = retrieval.Searcher(index, {"shape_dna": 1e308, "hks": 1e308})
    model = index.models()[0]
    other = ng.describe(ng.load_mesh(model.file), "shape_dna", n_eigenvalues=12)
    stored_fusion = index.descriptors("fusion")[1][0]
    (tmp_path / "broken.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    cases = [
        (searcher, (99,), {}, "no model of id 99"),
        (searcher, (-1,), {}, "no model of id -1"),
        (searcher, (2**70,), {}, "no model of id"),
        (searcher, (True,), {}, "target: expected"),
        (searcher, (1.0,), {}, "target: expected a model id"),
        (searcher, ([1],), {}, "target: expected a model id"),
        (searcher, (tmp_path / "missing.off",), {}, "target: .*missing.off"),
        (searcher, (tmp_path / "broken.off",), {}, "target: .*broken.off"),
        (searcher, (other,), {}, r"needs a 'shape_dna' descriptor .*\(n_eigenvalues\)"),
        (searcher, (stored_fusion,), {}, "'shape_dna' descriptor with parameters"),
        (
            fusion,
            (stored_fusion.members[0],),
            {},
            "needs a 'fusion' descriptor.*got no 'fusion' descriptor",
        ),
        (searcher, ({"shape_dna": other},), {}, "other parameters"),
        (searcher, (1,), {"k": 0}, "k: expected an integer >= 1"),
        (searcher, (1,), {"k": 2.0}, "k: expected an integer"),
        (searcher, (1,), {"k": True}, "k: expected an integer"),
        (searcher, (1,), {"include_query": 1}, "include_query: expected True or False"),
        (fusion, (ng.icosphere(0),), {}, "target: cannot describe it"),
        (huge, (1,), {}, "make distances overflow float64"),
    ]
    for which, args, keywords, match in cases:
        with pytest.raises(retrieval.RetrievalError, match=match):
            which.search(*args, **keywords)
    loose = retrieval.Searcher.from_descriptors([other, other], [1, 2])
    with pytest.raises(retrieval.RetrievalError, match="no open index"):
        loose.search(model.file)
    with pytest.raises(ng.NodalGraphError):  # the family: one except clause catches them all
        loose.search(3)


def test_bad_descriptor_collections_raise_one_retrieval_error(index):
    _, descriptors = index.descriptors("shape_dna")
    _, graphs = index.descriptors("nodal_graph")
    cases = [
        (([],), {}, "at least one descriptor"),
        ((descriptors[0],), {}, "sequence of nodalgraph.Descriptor"),
        (([descriptors[0], "x"],), {}, r"descriptors\[1\]: expected a nodalgraph.Descriptor"),
        (([descriptors[0], graphs[0]],), {}, r"descriptors\[1\]: a 'nodal_graph' descriptor"),
        ((descriptors[:2], [1, 1]), {}, "distinct"),
        ((descriptors[:2], [1]), {}, "expected 2 integers"),
        ((descriptors[:2], [1, 2.0]), {}, "expected 2 integers"),
        ((descriptors[:2], "12"), {}, "sequence of distinct integers"),
        ((descriptors[:2],), {"labels": ["a"]}, "labels: expected 2 strings"),
        ((descriptors[:2],), {"paths": [1, 2]}, "paths: expected 2 strings"),
    ]
    for args, keywords, match in cases:
        with pytest.raises(retrieval.RetrievalError, match=match):
            retrieval.Searcher.from_descriptors(*args, **keywords)
