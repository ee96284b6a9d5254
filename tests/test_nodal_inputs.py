"""The nodal stage under hostile input: scales, masks, index types, argument fuzzing, read-only
results. Every call gives a valid result or one `ng.NodalError` naming the argument."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import nodalgraph as ng

SPHERE = ng.icosphere(1)
RECTANGLE = ng.rectangle(1, 2, 6, 12, jitter=0.2, random_state=2)
SPECTRUM = ng.eigensolve(ng.laplacian(SPHERE, "fem_linear"), k=6)
CUBIC = ng.laplacian(ng.icosphere(0), "fem_cubic")


def _function(mesh, seed, zeros=0.0):
    rng = np.random.default_rng(seed)
    values = np.sin(mesh.vertices @ rng.normal(size=(3, 3)) * 3).sum(axis=1)
    values[rng.random(mesh.n_vertices) < zeros] = 0.0
    return values


def _same_decomposition(a, b, rtol=1e-12):
    assert np.array_equal(a.dof_labels, b.dof_labels)
    assert np.array_equal(a.face_labels, b.face_labels)
    assert np.array_equal(a.signs, b.signs)
    assert np.array_equal(a.adjacency, b.adjacency)
    assert np.array_equal(a.point_contacts, b.point_contacts)
    assert np.array_equal(a.euler_characteristics, b.euler_characteristics)
    assert np.array_equal(a.n_boundary_loops, b.n_boundary_loops)
    np.testing.assert_allclose(a.areas, b.areas, rtol=rtol)
    np.testing.assert_allclose(a.boundary_lengths, b.boundary_lengths, rtol=rtol)
    np.testing.assert_allclose(a.adjacency_lengths, b.adjacency_lengths, rtol=rtol)
    scale = np.abs(a.centroids).max()
    np.testing.assert_allclose(a.centroids, b.centroids, rtol=0, atol=rtol * scale)
    np.testing.assert_allclose(a.nodal_set.points, b.nodal_set.points, rtol=0, atol=rtol * scale)


# ---------------------------------------------------------------------------------------------
# Scale: the domains of f and c f are the same for every c > 0.


@pytest.mark.parametrize("scale", [1e-200, 1e160, 1e-300, 1e300])
def test_tiny_and_huge_scales_give_the_same_finite_domains(scale):
    mesh = RECTANGLE
    values = _function(mesh, 0)
    reference = ng.nodal_domains(mesh, values=values)
    scaled = ng.nodal_domains(mesh, values=scale * values)
    assert np.all(np.isfinite(scaled.areas)) and np.all(np.isfinite(scaled.centroids))
    _same_decomposition(reference, scaled)
    np.testing.assert_allclose(scaled.extreme_values, scale * reference.extreme_values)
    assert np.array_equal(
        ng.nodal_segmentation(mesh, values=values).face_labels,
        ng.nodal_segmentation(mesh, values=scale * values).face_labels,
    )


@given(
    exponent=st.floats(-300, 300),
    seed=st.integers(0, 2**32 - 1),
    zeros=st.sampled_from([0.0, 0.2]),
    mesh=st.sampled_from([SPHERE, RECTANGLE]),
)
def test_positive_scales_keep_labels_areas_adjacency(exponent, seed, zeros, mesh):
    # Magnitudes of the test functions lie in [1e-3, 3] or are exactly 0, so c f stays within
    # the normal floating-point range for every c in [1e-300, 1e300]: a sign is never lost.
    values = _function(mesh, seed, zeros)
    values = np.where(values == 0, 0.0, np.sign(values) * np.maximum(np.abs(values), 1e-3))
    if not values.any():
        values[0] = 1.0
    c = 10.0**exponent
    _same_decomposition(
        ng.nodal_domains(mesh, values=values), ng.nodal_domains(mesh, values=c * values)
    )


def test_a_huge_dynamic_range_stays_finite():
    values = _function(SPHERE, 3)
    values[0] = 1e300
    values[1:5] = 1e-300 * np.sign(values[1:5])
    decomposition = ng.nodal_domains(SPHERE, values=values)
    assert np.all(np.isfinite(decomposition.areas))
    assert decomposition.areas.sum() == pytest.approx(SPHERE.area, rel=1e-10)


# ---------------------------------------------------------------------------------------------
# Masked arrays, index types.


def test_masked_values_are_refused_unless_nothing_is_masked():
    values = _function(SPHERE, 1)
    masked = np.ma.masked_array(values, mask=np.arange(SPHERE.n_vertices) == 3)
    for function in (ng.nodal_domains, ng.nodal_set, ng.nodal_segmentation):
        with pytest.raises(ng.NodalError, match=r"values is a masked array with 1 masked.* \[3\]"):
            function(SPHERE, values=masked)
    plain = ng.nodal_domains(SPHERE, values=values)
    _same_decomposition(plain, ng.nodal_domains(SPHERE, values=np.ma.masked_array(values)))
    with pytest.raises(ng.NodalError, match="face labels are a masked array"):
        ng.Segmentation(SPHERE, np.ma.masked_array(plain.face_labels, mask=True))


INTEGER_TYPES = [np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64]


@pytest.mark.parametrize("kind", INTEGER_TYPES)
def test_numpy_integer_indices_are_indices(kind):
    reference = ng.nodal_domains(SPECTRUM, 3)
    _same_decomposition(reference, ng.nodal_domains(SPECTRUM, kind(3)), rtol=0)
    assert ng.nodal_domains(SPECTRUM, kind(3)).index == 3
    assert type(ng.nodal_domains(SPECTRUM, kind(3)).index) is int
    segmentation = ng.compose_segmentation(SPECTRUM, [(kind(3), kind(1))])
    assert np.array_equal(segmentation.face_labels >= 0, np.ones(SPHERE.n_faces, dtype=bool))


@pytest.mark.parametrize(
    "bad",
    [True, False, np.bool_(True), 2.0, np.float64(2.0), "2", b"2", None, [2], np.array([2]),
     0, 7, -1, np.uint64(2**64 - 1), np.int8(-1), 2**70],
)  # fmt: skip
@pytest.mark.parametrize("function", [ng.nodal_domains, ng.nodal_set, ng.nodal_segmentation])
def test_bad_indices_name_the_index(function, bad):
    with pytest.raises(ng.NodalError, match=rf"^{function.__name__}: index"):
        function(SPECTRUM, bad)


def test_index_and_values_are_not_interchangeable():
    values = SPECTRUM.eigenvectors[:, 2]
    with pytest.raises(ng.NodalError, match="index is the eigenfunction index of a Spectrum"):
        ng.nodal_domains(SPHERE, values)
    with pytest.raises(ng.NodalError, match="values is missing"):
        ng.nodal_domains(SPECTRUM.operator)
    with pytest.raises(ng.NodalError, match="values=... is for an Operator or a Mesh"):
        ng.nodal_domains(SPECTRUM, 3, values=values)
    with pytest.raises(ng.NodalError, match="for a function's values pass spectrum.operator"):
        ng.nodal_domains(SPECTRUM, values.tolist())
    decomposition = ng.nodal_domains(SPECTRUM, 3)
    with pytest.raises(ng.NodalError, match="takes neither index nor values"):
        ng.nodal_segmentation(decomposition, 3)


# ---------------------------------------------------------------------------------------------
# Argument fuzzing: a valid result, or a NodalError naming the argument.


def _arrays(n):
    return st.one_of(
        hnp.arrays(np.float64, n, elements=st.floats(allow_nan=True, allow_infinity=True)),
        hnp.arrays(np.float64, n, elements=st.floats(-1e300, 1e300, allow_subnormal=True)),
        hnp.arrays(np.int64, n, elements=st.integers(-3, 3)),
        hnp.arrays(np.float32, n, elements=st.floats(-1e4, 1e4, width=32)),
        hnp.arrays(np.bool_, n),
        hnp.arrays(np.complex128, n, elements=st.complex_numbers(max_magnitude=10)),
        st.integers(0, 3 * n).flatmap(lambda m: hnp.arrays(np.float64, m)),
        hnp.arrays(np.float64, (n, 1)),
        hnp.arrays(np.float64, n).map(lambda a: a.astype(str)),
        hnp.arrays(np.float64, n).map(lambda a: np.ma.masked_array(a, mask=a > 0.5)),
    )


_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(),
    st.text(max_size=4),
    st.sampled_from([np.int8(2), np.uint8(3), np.uint64(5), np.int64(7), np.float64(2), b"2"]),
    st.lists(st.integers(0, 9), max_size=3),
)

_sources = st.sampled_from(["spectrum", "operator", "mesh", "cubic", None, "mesh.off", 3])


def _source(name):
    return {
        "spectrum": SPECTRUM,
        "operator": SPECTRUM.operator,
        "mesh": SPHERE,
        "cubic": CUBIC,
    }.get(name, name)


def _check_error(exc: ng.NodalError, function: str, arguments: tuple[str, ...]):
    message = str(exc)
    assert message.startswith(f"{function}: "), message
    assert any(word in message for word in arguments), message


@given(
    function=st.sampled_from(["nodal_domains", "nodal_set", "nodal_segmentation"]),
    source=_sources,
    index=st.one_of(_scalars, st.integers(1, 6)),
    values=st.one_of(st.none(), _scalars, _arrays(SPHERE.n_vertices), _arrays(CUBIC.n_dofs)),
    by_keyword=st.booleans(),
)
@settings(max_examples=80)
def test_nodal_functions_give_a_result_or_name_the_argument(
    function, source, index, values, by_keyword
):
    call = getattr(ng, function)
    source = _source(source)
    arguments = ("source", "index", "values")
    try:
        if by_keyword:
            result = call(source, index=index, values=values)
        else:
            result = call(source, index, values=values)
    except ng.NodalError as exc:
        _check_error(exc, function, arguments)
        return
    # Valid: an eigenfunction by a true integer index, or finite real values of the right size.
    if isinstance(source, ng.Spectrum):
        assert values is None and int(index) == index and 1 <= index <= SPECTRUM.k
        expected = ng.nodal_domains(SPECTRUM, int(index))
    else:
        assert index is None
        expected = ng.nodal_domains(source, values=np.asarray(values, dtype=float))
        assert np.all(np.isfinite(np.asarray(values, dtype=float)))
    if function == "nodal_set":
        assert np.array_equal(result.segments, expected.nodal_set.segments)
    elif function == "nodal_segmentation":
        assert np.array_equal(result.face_labels, expected.face_labels)
    else:
        _same_decomposition(result, expected, rtol=0)
        mesh_area = result.mesh.area
        assert result.areas.sum() + result.nodal_area == pytest.approx(mesh_area, rel=1e-10)


_pick = st.tuples(st.one_of(st.integers(-1, 8), _scalars), st.one_of(st.integers(-2, 90), _scalars))


@given(
    spectrum=st.sampled_from([SPECTRUM, SPECTRUM.operator, None]),
    picks=st.one_of(
        st.lists(st.one_of(_pick, _scalars), max_size=3),
        _scalars,
        hnp.arrays(np.int64, st.tuples(st.integers(0, 3), st.just(2)), elements=st.integers(0, 3)),
    ),
    by=st.one_of(st.sampled_from(["domain", "face"]), _scalars),
    rest=st.one_of(st.sampled_from(["components", "single", "none"]), _scalars),
)
@settings(max_examples=80)
def test_compose_gives_a_segmentation_or_names_the_argument(spectrum, picks, by, rest):
    try:
        result = ng.compose_segmentation(spectrum, picks, by=by, rest=rest)
    except ng.NodalError as exc:
        _check_error(exc, "compose_segmentation", ("spectrum", "picks", "pick", "by", "rest"))
        return
    assert isinstance(result, ng.Segmentation)
    assert result.face_labels.shape == (SPHERE.n_faces,)
    assert result.signs.shape == (result.n_segments,)


# ---------------------------------------------------------------------------------------------
# Results are frozen values with read-only arrays.


def _arrays_of(value):
    """Every array a value exposes: fields and properties, and the arrays in tuples of them."""
    names = {f.name for f in dataclasses.fields(value)}
    names |= {
        n
        for n in dir(type(value))
        if isinstance(getattr(type(value), n), (property, functools.cached_property))
    }
    found = {}
    for name in sorted(names):
        item = getattr(value, name)
        if isinstance(item, np.ndarray):
            found[name] = item
        elif isinstance(item, tuple):
            found.update({f"{name}[{k}]": a for k, a in enumerate(item)})
    return found


def _results():
    values = _function(RECTANGLE, 5, zeros=0.1)
    decomposition = ng.nodal_domains(RECTANGLE, values=values)
    cubic = ng.nodal_domains(ng.eigensolve(CUBIC, k=4), 3)
    return {
        "NodalDecomposition": decomposition,
        "NodalDecomposition (P3)": cubic,
        "NodalSet": decomposition.nodal_set,
        "Segmentation": ng.nodal_segmentation(decomposition),
        "composed Segmentation": ng.compose_segmentation(SPECTRUM, [(2, 0)]),
        "overlay": ng.overlay_segmentations([decomposition, decomposition]),
        "CutMesh": ng.cut_along_nodal_lines(decomposition),
        "CourantReport": ng.courant_report(SPECTRUM),
    }


@pytest.mark.parametrize(("kind", "value"), list(_results().items()))
def test_every_array_of_a_result_is_read_only(kind, value):
    arrays = _arrays_of(value)
    assert len(arrays) >= 2, kind
    for name, array in arrays.items():
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0
        with pytest.raises(ValueError, match="read-only"):
            array.flat[:1] = 0
        assert not array.flags.writeable, (kind, name)
    field = dataclasses.fields(value)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(value, field, None)


def test_input_values_are_copied():
    values = _function(SPHERE, 6)
    decomposition = ng.nodal_domains(SPHERE, values=values)
    before = decomposition.areas.copy()
    values[:] = 1.0  # the caller's array stays the caller's
    assert not np.array_equal(decomposition.values, values)
    assert np.array_equal(decomposition.areas, before)
