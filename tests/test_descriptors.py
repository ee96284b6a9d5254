"""ng.describe and ng.descriptor_distance: invariances, eigenspaces, poses, the value, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import nodalgraph as ng
from nodalgraph.descriptors import (
    FUSION_KINDS,
    GRAPH_STATISTIC_SCALES,
    GRAPH_STATISTICS,
    REFERENCE_MEDIANS,
)
from tests.conftest import shared_path

KINDS = [kind for kind in ng.DESCRIPTOR_KINDS if kind != "fusion"]
# Small parameters where the defaults would only make the tests slower: every kind still reads
# 30 eigenfunctions, several soft bands and histograms.
SMALL = {
    "shape_dna": {"n_eigenvalues": 30},
    "hks": {"k": 30},
    "wks": {"k": 30},
    "nodal_counts": {"k": 30, "bands": 6},
    "critical_counts": {"k": 30, "bands": 6},
    "nodal_graph": {"k": 30, "bands": 6},
}


def _spectrum(mesh, k=31):
    return ng.eigensolve(ng.laplacian(mesh, "fem_linear"), k=k)


def _moved(mesh, seed):
    """A rotated, translated, uniformly scaled copy, vertices and faces renumbered, each face's
    corners rotated (the orientation kept)."""
    rng = np.random.default_rng(seed)
    rotation = Rotation.random(random_state=seed).as_matrix()
    vertices = 3.7 * mesh.vertices @ rotation.T + rng.normal(size=3) * 10
    order = rng.permutation(mesh.n_vertices)
    new_of_old = np.argsort(order)
    faces = new_of_old[mesh.faces][rng.permutation(mesh.n_faces)]
    faces = np.roll(faces, rng.integers(3), axis=1)
    return ng.Mesh(vertices[order], faces)


@pytest.fixture(scope="module")
def blob():
    return ng.synthetic_shape("blob", 3, resolution=1200)


@pytest.fixture(scope="module")
def blob_spectrum(blob):
    return _spectrum(blob)


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_is_invariant_to_motion_scale_and_numbering(kind, blob, blob_spectrum):
    # The operator is intrinsic and the eigenvalues scale by 1/3.7^2, which every kind divides
    # out through the area; renumbering changes the solver's start vector, so eigenpairs agree
    # to the solver's tolerance (~1e-10) and the descriptors to far less than their spread
    # between shapes (REFERENCE_MEDIANS).
    first = ng.describe(blob_spectrum, kind, **SMALL[kind])
    for seed in (1, 2):
        second = ng.describe(_spectrum(_moved(blob, seed)), kind, **SMALL[kind])
        assert ng.descriptor_distance(first, second) <= 1e-6 * REFERENCE_MEDIANS[kind]


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_ignores_the_signs_of_the_eigenvectors(kind, blob_spectrum):
    signs = np.where(np.arange(blob_spectrum.k) % 3 == 1, -1.0, 1.0)
    flipped = ng.Spectrum(
        blob_spectrum.operator,
        blob_spectrum.eigenvalues,
        blob_spectrum.eigenvectors * signs,
        blob_spectrum.residuals,
        blob_spectrum.method,
    )
    first = ng.describe(blob_spectrum, kind, **SMALL[kind])
    second = ng.describe(flipped, kind, **SMALL[kind])
    assert ng.descriptor_distance(first, second) <= 1e-9 * REFERENCE_MEDIANS[kind]


@pytest.fixture(scope="module")
def sphere_pair():
    # The icosphere keeps the sphere's eigenvalues 2, 6, 12 (times 4 pi / area) as exact
    # multiple eigenvalues (the icosahedral group); renumbering makes the solver return another
    # basis of each eigenspace, and the rotation another embedding.
    sphere = ng.icosphere(3)
    return _spectrum(sphere, 50), _spectrum(_moved(sphere, 5), 50)


STABLE = [kind for kind in KINDS if kind != "critical_counts"]


@pytest.mark.parametrize("kind", STABLE)
def test_a_rotated_sphere_has_distance_zero_despite_its_multiple_eigenvalues(kind, sphere_pair):
    first, second = (ng.describe(spectrum, kind, **SMALL[kind]) for spectrum in sphere_pair)
    assert ng.descriptor_distance(first, second) <= 1e-3 * REFERENCE_MEDIANS[kind]


def test_critical_counts_of_a_rotated_sphere_differ_by_little(sphere_pair):
    # Not ~0, and not because of the basis: an eigenspace of the sphere holds functions with
    # degenerate critical sets (a zonal harmonic has circles of extrema), which a mesh breaks
    # into pairs of minima and saddles whose number depends on rounding. The paper's Figure 17
    # makes the point: critical points are far less stable than nodal domains. Measured: 0.2 %
    # to 1.6 % of the median distance between shapes on icospheres 3 and 4.
    kind = "critical_counts"
    first, second = (ng.describe(spectrum, kind, **SMALL[kind]) for spectrum in sphere_pair)
    assert ng.descriptor_distance(first, second) <= 3e-2 * REFERENCE_MEDIANS[kind]


def test_eigenspaces_give_the_same_nodal_counts_in_any_basis(sphere_pair):
    # The counts of each eigenspace's own basis (pivoted QR) do not depend on the basis the
    # solver returned: eigenfunction by eigenfunction, not only pooled.
    first, second = (ng.describe(spectrum, "nodal_counts", k=35) for spectrum in sphere_pair)
    np.testing.assert_array_equal(first.arrays["counts"], second.arrays["counts"])
    # l = 1: three functions with two domains each (any linear function on a sphere).
    np.testing.assert_array_equal(first.arrays["counts"][:3], [2, 2, 2])


@pytest.mark.slow
def test_a_rotated_symmetric_torus_has_distance_zero():
    import trimesh

    ring = trimesh.creation.torus(
        major_radius=1.0, minor_radius=0.4, major_sections=48, minor_sections=20
    )
    torus = ng.Mesh(ring.vertices, ring.faces)
    first = _spectrum(torus)
    second = _spectrum(_moved(torus, 7))
    for kind in STABLE:
        a, b = ng.describe(first, kind, **SMALL[kind]), ng.describe(second, kind, **SMALL[kind])
        assert ng.descriptor_distance(a, b) <= 1e-3 * REFERENCE_MEDIANS[kind], kind


POSE_FAMILIES = ("sumner_cat", "sumner_lion", "tosca_centaur", "tosca_horse")


@pytest.mark.slow
def test_poses_of_one_family_are_closer_than_other_families():
    names, descriptors = [], []
    for family in POSE_FAMILIES:
        folder = shared_path("poses", family)
        for path in sorted(folder.glob("*.gz")):
            mesh = ng.load_mesh(path)
            descriptors.append(ng.describe(mesh, "nodal_graph", max_vertices=3000))
            names.append(family)
    names = np.array(names)
    n = len(names)
    distances = np.array(
        [
            [ng.descriptor_distance(descriptors[a], descriptors[b]) for b in range(n)]
            for a in range(n)
        ]
    )
    np.fill_diagonal(distances, np.inf)
    # Every pose's nearest neighbour is a pose of its own family ...
    np.testing.assert_array_equal(names[distances.argmin(axis=1)], names)
    np.fill_diagonal(distances, 0.0)
    # ... and each family is closer to itself, on average, than to any other family. (Not every
    # pair: the Sumner cat and lion are both felines, and one cat pose is closer to a lion than
    # to the cat's reference pose; benchmarks/README.md, "Descriptors", has the matrix.)
    for family in POSE_FAMILIES:
        inside = names == family
        pairs = inside.sum() * (inside.sum() - 1)
        within = distances[np.ix_(inside, inside)].sum() / pairs
        for other in POSE_FAMILIES:
            if other != family:
                between = distances[np.ix_(inside, names == other)].mean()
                assert within < between, (family, other, within, between)


def test_describe_from_a_mesh_does_everything(blob):
    described = ng.describe(blob, "shape_dna", n_eigenvalues=20)
    assert described.kind == "shape_dna"
    assert dict(described.parameters) == {
        "operator": "fem_linear",
        "max_vertices": 5000,
        "n_eigenvalues": 20,
    }
    assert described.version == ng.__version__
    from_spectrum = ng.describe(_spectrum(blob, 21), "shape_dna", n_eigenvalues=20)
    np.testing.assert_allclose(
        described.arrays["values"], from_spectrum.arrays["values"], rtol=1e-9
    )
    # Weyl's law: lambda_i * area / (i - 1) tends to 4 pi.
    assert 0.5 * 4 * np.pi < described.arrays["values"][-1] < 2 * 4 * np.pi


def test_max_vertices_simplifies_first(blob):
    coarse = ng.describe(blob, "shape_dna", n_eigenvalues=10, max_vertices=400)
    assert coarse.parameters["max_vertices"] == 400
    reference = ng.describe(ng.simplify(blob, 400, 3.0), "shape_dna", n_eigenvalues=10)
    np.testing.assert_allclose(coarse.arrays["values"], reference.arrays["values"], rtol=1e-9)


@pytest.fixture(scope="module")
def full_spectra(blob):
    """Spectra long enough for the default parameters: the blob and a capsule."""
    capsule = ng.synthetic_shape("capsule", 1, resolution=800)
    return _spectrum(blob, 101), _spectrum(capsule, 101)


def test_fusion_is_the_weighted_sum_of_its_members(full_spectra):
    kinds = ("shape_dna", "hks")
    a, b = (ng.describe(s, "fusion", kinds=kinds, weights=(2.0, 0.5)) for s in full_spectra)
    assert [member.kind for member in a.members] == list(kinds)
    expected = (
        2.0 * ng.descriptor_distance(a.members[0], b.members[0]) / REFERENCE_MEDIANS["shape_dna"]
        + 0.5 * ng.descriptor_distance(a.members[1], b.members[1]) / REFERENCE_MEDIANS["hks"]
    )
    assert ng.descriptor_distance(a, b) == pytest.approx(expected, rel=1e-12)


def test_default_fusion_members(full_spectra):
    first, second = (ng.describe(s, "fusion") for s in full_spectra)
    assert tuple(member.kind for member in first.members) == FUSION_KINDS
    assert ng.descriptor_distance(first, first) == 0.0
    assert ng.descriptor_distance(first, second) > 0


def test_distance_is_symmetric_and_positive(blob_spectrum, sphere_pair):
    for kind in KINDS:
        a = ng.describe(blob_spectrum, kind, **SMALL[kind])
        b = ng.describe(sphere_pair[0], kind, **SMALL[kind])
        assert ng.descriptor_distance(a, b) == ng.descriptor_distance(b, a) > 0
        assert ng.descriptor_distance(a, a) == 0


def test_descriptors_are_deterministic_and_read_only(blob_spectrum):
    for kind in KINDS:
        first = ng.describe(blob_spectrum, kind, **SMALL[kind])
        second = ng.describe(blob_spectrum, kind, **SMALL[kind])
        for name, array in first.arrays.items():
            np.testing.assert_array_equal(array, second.arrays[name])
            assert not array.flags.writeable
        with pytest.raises(TypeError):
            first.parameters["k"] = 3


def test_json_round_trip(full_spectra):
    fused = ng.describe(full_spectra[0], "fusion", kinds=("shape_dna", "nodal_graph"))
    text = json.dumps(fused.to_dict())
    back = ng.Descriptor.from_dict(json.loads(text))
    assert back.kind == "fusion" and dict(back.parameters) == dict(fused.parameters)
    assert ng.descriptor_distance(back, fused) == 0.0


def test_p3_operator_open_surface_and_two_components():
    rectangle = ng.rectangle(2.3, 1.0, 23, 10)
    spectrum = ng.eigensolve(ng.laplacian(rectangle, "fem_cubic"), k=16)
    counts = ng.describe(spectrum, "nodal_counts", k=10, bands=3)
    # Neumann modes cos(m pi x / 2.3) cos(n pi y), eigenvalues pi^2 ((m / 2.3)^2 + n^2), all
    # simple, so each count is that of the eigenfunction itself: (1,0), (2,0), (0,1) have
    # (m + 1)(n + 1) domains (later modes cross their nodal lines between vertices, where the
    # PL interpolant joins two diagonal domains).
    np.testing.assert_array_equal(counts.arrays["counts"][:3], [2, 3, 2])
    expected = [ng.nodal_domains(spectrum, i).n_domains for i in range(2, 12)]
    np.testing.assert_array_equal(counts.arrays["counts"], expected)
    sphere = ng.icosphere(2)
    shifted = sphere.vertices * 0.5 + 5.0
    pair = ng.Mesh(
        np.vstack([sphere.vertices, shifted]),
        np.vstack([sphere.faces, sphere.faces + sphere.n_vertices]),
    )
    spectrum = ng.eigensolve(ng.laplacian(pair, "fem_linear"), k=14)
    counts = ng.describe(spectrum, "nodal_counts", k=12, bands=3)
    # Two constants skipped; every eigenfunction lives on one sphere (the other is quiet):
    # the big sphere's l = 1 (2 domains) and l = 2 (3 domains, zonal kernels), then the small
    # sphere's l = 1, at 4 times the big one's eigenvalue (the 12th is one function of the big
    # sphere's l = 3 space, cut by k: a basis-dependent count, left out).
    np.testing.assert_array_equal(counts.arrays["counts"][:11], [2, 2, 2, 3, 3, 3, 3, 3, 2, 2, 2])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda s: ng.describe(s, "colour"), "unknown kind 'colour'"),
        (lambda s: ng.describe(s, "hks", times=3), "unknown parameter"),
        (lambda s: ng.describe(s, "hks", k=2.5), "k must be an integer"),
        (lambda s: ng.describe(s, "hks", k=1), "k must be in 2"),
        (lambda s: ng.describe(s, "hks", log_range=-1), "log_range must be finite and > 0"),
        (lambda s: ng.describe(s, "shape_dna", n_eigenvalues=200), "need 200 non-constant"),
        (lambda s: ng.describe(s, "shape_dna", operator="cotan"), "apply to a mesh"),
        (lambda s: ng.describe("mesh.off"), "source must be a nodalgraph Mesh or Spectrum"),
        (lambda s: ng.describe(s, "fusion", kinds=("hks", "hks")), "distinct kinds"),
        (lambda s: ng.describe(s, "fusion", kinds="hks"), "sequence of kind names"),
        (lambda s: ng.describe(s, "fusion", kinds=("hks",), weights=(1, 2)), "one each"),
        (
            lambda s: ng.describe(s, "fusion", kinds=("shape_dna", "hks"), weights=(5e-324, 1)),
            r"weights must be finite and > 0 \(a normal float, at least 2.2250738585072014e-308\)",
        ),
        (
            lambda s: ng.describe(s, "fusion", kinds=("shape_dna", "hks"), weights=(10**400, 1)),
            "weights must be finite and > 0",
        ),
        (lambda s: ng.describe(s, "hks", log_range=1e-310), "log_range must be finite and > 0"),
    ],
)
def test_bad_arguments(call, match, blob_spectrum):
    with pytest.raises(ng.DescriptorError, match=match):
        call(blob_spectrum)


def test_bad_mesh_arguments(blob):
    with pytest.raises(ng.DescriptorError, match="operator must be one of"):
        ng.describe(blob, "shape_dna", operator="cotan")
    with pytest.raises(ng.DescriptorError, match="max_vertices must be"):
        ng.describe(blob, "shape_dna", max_vertices=10)


def test_incomparable_descriptors(blob_spectrum):
    a = ng.describe(blob_spectrum, "shape_dna", n_eigenvalues=10)
    b = ng.describe(blob_spectrum, "shape_dna", n_eigenvalues=12)
    c = ng.describe(blob_spectrum, "hks", k=20)
    with pytest.raises(ng.DescriptorError, match="different parameters"):
        ng.descriptor_distance(a, b)
    with pytest.raises(ng.DescriptorError, match="different kinds"):
        ng.descriptor_distance(a, c)
    with pytest.raises(ng.DescriptorError, match="must be a Descriptor"):
        ng.descriptor_distance(a, a.arrays["values"])


def test_from_dict_refuses_malformed_data():
    with pytest.raises(ng.DescriptorError, match="missing field"):
        ng.Descriptor.from_dict({"kind": "hks"})
    with pytest.raises(ng.DescriptorError, match="unknown kind"):
        ng.Descriptor.from_dict({"kind": "x", "parameters": {}, "arrays": {}, "version": "0"})
    with pytest.raises(ng.DescriptorError, match="not numeric"):
        ng.Descriptor.from_dict(
            {"kind": "hks", "parameters": {}, "arrays": {"histograms": ["a"]}, "version": "0"}
        )


def test_pairwise_distances_are_the_pairwise_function(blob_spectrum, sphere_pair, full_spectra):
    spectra = [blob_spectrum, *sphere_pair]
    for kind in KINDS:
        described = [ng.describe(s, kind, **SMALL[kind]) for s in spectra]
        matrix = ng.descriptor_distances(described)
        expected = [[ng.descriptor_distance(a, b) for b in described] for a in described]
        np.testing.assert_allclose(
            matrix, expected, rtol=1e-12, atol=1e-12 * REFERENCE_MEDIANS[kind]
        )
        assert ng.descriptor_distances(described[:1], described).shape == (1, 3)
    fused = [ng.describe(s, "fusion") for s in full_spectra]
    np.testing.assert_allclose(
        ng.descriptor_distances(fused)[0, 1], ng.descriptor_distance(*fused), rtol=1e-12
    )


def test_distance_features_give_each_kinds_distance_by_its_formula(blob_spectrum, sphere_pair):
    spectra = [blob_spectrum, *sphere_pair]
    for kind in KINDS:
        described = [
            ng.describe(s, kind, **SMALL[kind], n_times=3)
            if kind == "hks"
            else ng.describe(s, kind, **SMALL[kind])
            for s in spectra
        ]
        name, parameters = ng.DISTANCE_ARRAYS[kind], described[0].parameters
        arrays = np.stack([d.arrays[name] for d in described])
        features = ng.distance_features(kind, parameters, arrays.reshape(len(arrays), -1))
        distances = ng.feature_distances(kind, features[:1], features)
        # The formulas of descriptor_distance's docstring, written out pair by pair.
        first, rest = arrays[0], arrays
        if kind == "shape_dna":
            expected = np.sqrt(((first - rest) ** 2).sum(axis=1))
        elif kind == "nodal_graph":
            scales = np.array([GRAPH_STATISTIC_SCALES[s] for s in GRAPH_STATISTICS])
            expected = (np.abs(first - rest) / scales).sum(axis=(1, 2))
        elif kind in ("nodal_counts", "critical_counts"):
            expected = np.abs(first - rest).sum(axis=1)
        else:
            total = first + rest
            terms = np.divide((first - rest) ** 2, total, out=np.zeros_like(total), where=total > 0)
            expected = 0.5 * terms.sum(axis=(1, 2)) / first.shape[0]
        assert ng.DISTANCE_METRICS[kind] in ("euclidean", "cityblock", "chi_squared")
        np.testing.assert_allclose(distances[0], expected, rtol=1e-12, atol=1e-300)
        # descriptor_distances is made of these two functions: equal to the bit.
        assert np.array_equal(distances, ng.descriptor_distances(described[:1], described))


def test_chi_squared_features_in_blocks_are_the_formula():
    # More rows than one block holds (CHI_SQUARED_BLOCK entries): the blocks' sums are the sums.
    rng = np.random.default_rng(0)
    first, second = rng.random((2, 256)), rng.random((700, 256))
    second[3] = 0.0
    second[5, :10] = -first[0, :10]  # x + y = 0: left out
    expected = []
    for row in first:
        total = row + second
        terms = np.divide((row - second) ** 2, total, out=np.zeros_like(total), where=total > 0)
        expected.append(0.5 * terms.sum(axis=1))
    got = ng.feature_distances("hks", first, second)
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=0)
    assert np.array_equal(got[:, 600:], ng.feature_distances("wks", first, second[600:]))


def test_distance_features_refuse_bad_input(blob_spectrum):
    descriptor = ng.describe(blob_spectrum, "shape_dna", n_eigenvalues=10)
    values = descriptor.arrays["values"][None]
    with pytest.raises(ng.DescriptorError, match="kind must be one of"):
        ng.distance_features("fusion", descriptor.parameters, values)
    with pytest.raises(ng.DescriptorError, match="stacked has 10 columns.*have 12"):
        ng.distance_features("shape_dna", {"n_eigenvalues": 12}, values)
    with pytest.raises(ng.DescriptorError, match="unknown parameter"):
        ng.distance_features("shape_dna", {"bands": 12}, values)
    with pytest.raises(ng.DescriptorError, match="NaN or infinite"):
        ng.distance_features("shape_dna", descriptor.parameters, values * np.nan)
    with pytest.raises(ng.DescriptorError, match="numeric matrix"):
        ng.distance_features("shape_dna", descriptor.parameters, values[0])
    with pytest.raises(ng.DescriptorError, match="first has 10 columns and second 9"):
        ng.feature_distances("shape_dna", values, values[:, :9])
    with pytest.raises(ng.DescriptorError, match="numeric matrix"):
        ng.feature_distances("hks", [["a"]], values)
    with pytest.raises(ng.DescriptorError, match="second holds NaN"):
        ng.feature_distances("shape_dna", values, values * np.nan)
    # Unchecked (a caller that checked its matrix once): NaN passes through, as in SciPy.
    assert np.isnan(ng.feature_distances("shape_dna", values, values * np.nan, check_finite=False))


def test_pairwise_distances_refuse_mixed_lists(blob_spectrum):
    a = ng.describe(blob_spectrum, "shape_dna", n_eigenvalues=10)
    b = ng.describe(blob_spectrum, "shape_dna", n_eigenvalues=12)
    with pytest.raises(ng.DescriptorError, match=r"descriptors\[1\] is a 'shape_dna' descriptor"):
        ng.descriptor_distances([a, b])
    with pytest.raises(ng.DescriptorError, match="is empty"):
        ng.descriptor_distances([])
    with pytest.raises(ng.DescriptorError, match="sequence of Descriptor"):
        ng.descriptor_distances(a)
    with pytest.raises(ng.DescriptorError, match="different parameters"):
        ng.descriptor_distances([a], [b])


def _edited(descriptor, change):
    data = json.loads(json.dumps(descriptor.to_dict()))
    change(data)
    return data


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda d: d["arrays"].pop("bands"), "has arrays"),
        (lambda d: d["arrays"].update(extra=[1.0]), "has arrays"),
        (lambda d: d["arrays"].update(bands=d["arrays"]["bands"][:1]), "has arrays"),
        (lambda d: d["arrays"]["bands"][0].__setitem__(0, None), "NaN or infinite"),
        (lambda d: d["arrays"]["bands"][0].__setitem__(0, 10**400), "not numeric"),
        (lambda d: d["arrays"]["bands"][0].__setitem__(0, 1e308), "beyond 1e"),
        (lambda d: d["arrays"]["bands"][0].__setitem__(0, True), "true/false"),
        (lambda d: d["arrays"].update(bands="x"), "has arrays|not numeric"),
        (lambda d: d.update(arrays=[1, 2]), "arrays must be a mapping"),
        (lambda d: d.update(parameters=[1, 2]), "parameters must be a mapping"),
        (lambda d: d.update(kind="hks"), "unknown parameter"),
        (lambda d: d["parameters"].update(k="x"), "k must be an integer"),
        (lambda d: d["parameters"].update(bands=-4), "bands must be in"),
        (lambda d: d["parameters"].pop("bands"), "lack bands"),
        (lambda d: d["parameters"].update(operator=["fem_linear"]), "not an operator kind"),
        (lambda d: d.update(version={"a": 1}), "version must be a string"),
        (lambda d: d.update(members="x"), "members must be a list"),
        (lambda d: d.update(members=[{"kind": "hks"}]), r"members\[0\]: missing field"),
    ],
)
def test_from_dict_refuses_edited_descriptors(change, match, blob_spectrum):
    described = ng.describe(blob_spectrum, "nodal_graph", **SMALL["nodal_graph"])
    with pytest.raises(ng.DescriptorError, match=match):
        ng.Descriptor.from_dict(_edited(described, change))


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda d: d.update(members=[]), "members' kinds"),
        (lambda d: d["members"].reverse(), "members' kinds"),
        (lambda d: d["parameters"].update(weights=[1.0, float("nan")]), "weights must be finite"),
        (lambda d: d["parameters"].update(weights=[1.0]), "one each"),
        (lambda d: d["arrays"].update(x=[1.0]), "no arrays"),
        (lambda d: d["members"][0].update(kind="fusion", members=[dict(d)]), "not fusions"),
    ],
)
def test_from_dict_refuses_edited_fusions(change, match, full_spectra):
    fused = ng.describe(full_spectra[0], "fusion", kinds=("shape_dna", "hks"), weights=(1.0, 2.0))
    fused = ng.Descriptor.from_dict(fused.to_dict())
    with pytest.raises(ng.DescriptorError, match=match):
        ng.Descriptor.from_dict(_edited(fused, change))


def test_descriptor_values_are_checked_when_made():
    with pytest.raises(ng.DescriptorError, match="unknown kind"):
        ng.Descriptor("nope", {}, {}, "0.1.0")
    with pytest.raises(ng.DescriptorError, match="not an operator kind"):
        ng.Descriptor("shape_dna", {}, {"values": [1.0]}, "0.1.0")


def test_describe_refuses_unhashable_and_odd_kinds(blob, blob_spectrum):
    with pytest.raises(ng.DescriptorError, match="operator must be one of"):
        ng.describe(blob, "shape_dna", operator=["fem_linear"])
    with pytest.raises(ng.DescriptorError, match="sequence of kind names"):
        ng.describe(blob_spectrum, "fusion", kinds=5)
    with pytest.raises(ng.DescriptorError, match="sequence of kind names"):
        ng.describe(blob_spectrum, "fusion", kinds={"hks": 5})


def test_a_symmetric_shape_renumbered_keeps_its_nodal_descriptors():
    # An ellipsoid's eigenfunctions odd under a symmetry plane vanish on the plane's vertices;
    # computed, they are rounding there (~1e-15), whose signs changed with the numbering and
    # made sliver domains before such values were taken as the zeros they are.
    sphere = ng.icosphere(3)
    ellipsoid = ng.Mesh(sphere.vertices * (1.0, 1.3, 0.8), sphere.faces)
    first, second = _spectrum(ellipsoid), _spectrum(_moved(ellipsoid, 4))
    for kind in ("nodal_graph", "nodal_counts"):
        a, b = ng.describe(first, kind, **SMALL[kind]), ng.describe(second, kind, **SMALL[kind])
        assert ng.descriptor_distance(a, b) <= 1e-6 * REFERENCE_MEDIANS[kind], kind
