"""Property tests of the arguments of `ng.laplacian`: every kind, every argument type a caller
may pass (numpy scalars included). Either the operator equals the one built from plain Python
arguments, or the call raises `ng.OperatorError` naming the bad argument; nothing else."""

from __future__ import annotations

import math
import re
import warnings
from numbers import Real

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial import cKDTree

import nodalgraph as ng

KINDS = sorted(ng.operator_kinds())
BOUNDARIES = ("neumann", "dirichlet")
CLOSED = ng.icosphere(1)
OPEN = ng.rectangle(1.0, 2.0, 3, 5)

#: Numeric types a caller may hold a number in; bools are numbers to NumPy but not here.
NUMBER_TYPES = (float, int, np.float64, np.float32, np.float16, np.int64, np.int32, np.uint8)


def _flat_limit(mesh) -> float:
    """Belkin's largest t: the squared diagonal of the bounding box (the kernel is flat there)."""
    extent = np.ptp(mesh.vertices, axis=0)
    return float(extent @ extent)


def _isolating_t(mesh, cutoff: float) -> float:
    """The t below which some vertex has no neighbour within Belkin's cut-off radius."""
    distance, _ = cKDTree(mesh.vertices).query(mesh.vertices, k=2)
    return float(distance[:, 1].max() ** 2 / (4.0 * math.log(1.0 / cutoff)))


def _number(value_strategy):
    """A value of `value_strategy` in one of `NUMBER_TYPES` (what it rounds to there)."""

    def convert(pair):
        value, kind = pair
        if kind in (int, np.int64, np.int32, np.uint8):
            value = int(min(max(value, 0), 255)) if kind is np.uint8 else int(value)
        with np.errstate(over="ignore"):
            return kind(value)

    finite = value_strategy.filter(lambda v: math.isfinite(v) and abs(v) < 1e18)
    return st.tuples(finite, st.sampled_from(NUMBER_TYPES)).map(convert)


NOT_NUMBERS = st.sampled_from(
    [None, "0.1", b"0.1", True, False, np.bool_(True), [0.1], (0.1,), np.array([0.1]), 1j, {}]
)
ODD_FLOATS = st.sampled_from([0.0, -0.0, -1.0, math.nan, math.inf, -math.inf, 1e300, -1e300])


def _option_value(low: float, high: float):
    """Values of an option, valid (between `low` and `high`) or not, in every number type."""
    inside = st.floats(low, high).map(float)
    return st.one_of(
        _number(inside), _number(st.floats(-1e3, 1e3)), ODD_FLOATS, _number(ODD_FLOATS), NOT_NUMBERS
    )


@st.composite
def arguments(draw):
    """(mesh, kind, boundary, options) with any mix of valid and invalid values."""
    mesh = draw(st.sampled_from([CLOSED, OPEN]))
    kind = draw(
        st.one_of(
            st.sampled_from(KINDS),
            st.sampled_from(KINDS).map(np.str_),
            st.sampled_from([None, 3, "FEM_LINEAR", "fem", "", b"fem_linear", ["graph"]]),
            st.text(max_size=12),
        )
    )
    boundary = draw(
        st.one_of(
            st.sampled_from(BOUNDARIES),
            st.sampled_from(BOUNDARIES).map(np.str_),
            st.sampled_from([None, "Neumann", "robin", 0, ("neumann",)]),
        )
    )
    options = {}
    if draw(st.booleans()):
        cutoff = draw(st.one_of(st.none(), _option_value(1e-12, 0.5)))
        if cutoff is not None:
            options["cutoff"] = cutoff
        plain_cutoff = float(cutoff) if _valid_number(cutoff, 0.0, 1.0) else 1e-8
        low = _isolating_t(CLOSED, plain_cutoff) * 1.01
        t = draw(st.one_of(st.none(), _option_value(low, 0.99 * _flat_limit(CLOSED))))
        if t is not None:
            options["t"] = t
    if draw(st.integers(0, 4)) == 0:
        options[draw(st.sampled_from(["T", "h", "sigma", "foo"]))] = 1.0
    return mesh, kind, boundary, options


def _valid_number(value, low: float, high: float) -> bool:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real):
        return False
    return math.isfinite(float(value)) and low < float(value) < high


#: How each refused argument is named in the error.
NAMED = {
    "kind": r"unknown operator kind",
    "boundary": r"boundary must be one of",
    "belkin": r"'belkin' is defined on closed meshes only",
    "t": r"belkin option t |belkin with t=",
    "cutoff": r"belkin option cutoff ",
}


def _named(problem: str) -> str:
    if problem.startswith("unknown "):
        return rf"unknown option \[.*'{problem.removeprefix('unknown ')}'"
    return NAMED[problem]


def _problems(mesh, kind, boundary, options) -> set[str]:
    """The arguments a strict reference refuses, from their values alone (see `NAMED`)."""
    problems = set()
    if not (isinstance(kind, str) and kind in KINDS):
        return {"kind"}
    if not (isinstance(boundary, str) and boundary in BOUNDARIES):
        problems.add("boundary")
    allowed = {"t", "cutoff"} if kind == "belkin" else set()
    problems |= {f"unknown {name}" for name in set(options) - allowed}
    if kind == "belkin" and not problems:
        if not mesh.is_closed:
            problems.add("belkin")  # closed meshes only: the kind is what to change
        if "cutoff" in options and not _valid_number(options["cutoff"], 0.0, 1.0):
            problems.add("cutoff")
        cutoff = float(options.get("cutoff", 1e-8)) if "cutoff" not in problems else 1e-8
        if "t" in options:
            t = options["t"]
            if not _valid_number(t, 0.0, _flat_limit(mesh)):
                problems.add("t")
            elif mesh.is_closed and float(t) < _isolating_t(mesh, cutoff):
                problems.add("t")
    return problems


def _plain(value):
    """The plain Python value a strict caller would have passed."""
    if isinstance(value, np.str_):
        return str(value)
    if isinstance(value, np.generic):
        return float(value)
    return float(value) if isinstance(value, int) else value


def _same_operator(a: ng.Operator, b: ng.Operator) -> None:
    assert (a.kind, a.boundary, a.order, a.lumped) == (b.kind, b.boundary, b.order, b.lumped)
    assert type(a.kind) is str and type(a.boundary) is str
    for name in ("stiffness", "mass"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.array_equal(x.indptr, y.indptr) and np.array_equal(x.indices, y.indices)
        assert np.array_equal(x.data, y.data)  # to the bit: the same floats went in
    assert np.array_equal(a.dof_positions, b.dof_positions)
    assert np.array_equal(a.element_dofs, b.element_dofs)
    assert np.array_equal(a.boundary_dofs, b.boundary_dofs)
    assert dict(a.parameters) == dict(b.parameters)
    assert all(type(v) is float for v in a.parameters.values())


@given(arguments())
def test_laplacian_arguments_give_the_reference_operator_or_name_the_argument(args):
    mesh, kind, boundary, options = args
    problems = _problems(mesh, kind, boundary, options)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ng.MeshWarning)  # dirichlet on a closed mesh
        if problems:
            with pytest.raises(ng.OperatorError) as info:
                ng.laplacian(mesh, kind, boundary, **options)
            message = str(info.value)
            assert message.startswith("laplacian: ")
            assert any(re.search(_named(name), message) for name in problems), (problems, message)
            return
        operator = ng.laplacian(mesh, kind, boundary, **options)
        reference = ng.laplacian(
            mesh, str(kind), str(boundary), **{k: _plain(v) for k, v in options.items()}
        )
    _same_operator(operator, reference)


@pytest.mark.parametrize("kind", KINDS)
def test_every_array_of_an_operator_is_read_only(kind):
    mesh = CLOSED if kind == "belkin" else OPEN
    operator = ng.laplacian(mesh, kind, "dirichlet" if kind != "belkin" else "neumann")
    arrays = {
        "dof_positions": operator.dof_positions,
        "element_dofs": operator.element_dofs,
        "boundary_dofs": operator.boundary_dofs,
        "free_dofs": operator.free_dofs,
    }
    for name in ("stiffness", "mass", "function_mass"):
        matrix = getattr(operator, name)
        arrays |= {
            f"{name}.{part}": getattr(matrix, part) for part in ("data", "indices", "indptr")
        }
    if operator.eigenvector_scaling is not None:
        arrays["eigenvector_scaling"] = operator.eigenvector_scaling
    for name, array in arrays.items():
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0
        assert not array.flags.writeable, name
    with pytest.raises(TypeError):
        operator.parameters["t"] = 1.0  # a read-only mapping
    # Arithmetic makes new matrices, and a copy can be edited.
    copy = operator.stiffness.copy()
    copy.data[:] = 0.0
    assert abs(operator.stiffness).sum() > 0 and (2 * operator.stiffness).data.flags.writeable


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"t": 1e300}, r"belkin option t must be positive and below 12"),
        ({"t": 10**400}, r"belkin option t must be positive and finite, got inf"),
        ({"t": -1}, "belkin option t must be positive and finite"),
        ({"t": math.nan}, "belkin option t must be positive and finite"),
        ({"t": "x"}, "belkin option t must be a real number, got 'x'"),
        ({"t": np.bool_(True)}, "belkin option t must be a real number"),
        ({"t": 0.1, "h": 1}, r"'belkin' got an unknown option \['h'\]; its options are"),
    ],
)
def test_issue_examples(options, match):
    with pytest.raises(ng.OperatorError, match=match):
        ng.laplacian(CLOSED, "belkin", **options)


def test_numpy_scalars_are_their_values():
    plain = ng.laplacian(CLOSED, "belkin", t=0.25, cutoff=1e-6)
    for t, cutoff in [(np.float64(0.25), np.float64(1e-6)), (np.float32(0.25), np.float16(1e-6))]:
        op = ng.laplacian(CLOSED, np.str_("belkin"), np.str_("neumann"), t=t, cutoff=cutoff)
        assert op.parameters["t"] == 0.25  # 0.25 is exact in float32
        if cutoff.dtype == np.float64:
            _same_operator(op, plain)
        else:
            assert op.parameters["cutoff"] == float(np.float16(1e-6))


#: How each kind's matrices scale when the mesh is scaled by s: stiffness by s**a, mass by s**b
#: (cotangent weights are angles, areas scale as s**2; Levy's forms divide by the areas).
SCALING = {
    "graph": (0, 0),
    "pinkall_polthier": (0, 0),
    "levy": (-2, 0),
    "levy_vallet": (-2, 0),
}


@pytest.mark.parametrize("scale", [1e-60, 1e80, 1e150])
@pytest.mark.parametrize("kind", KINDS)
def test_extreme_scales_give_the_scaled_operator_or_ask_to_rescale(kind, scale):
    mesh = CLOSED
    try:
        scaled = ng.Mesh(mesh.vertices * scale, mesh.faces)
    except ng.MeshError:
        return  # refused at the boundary: a clear answer too
    try:
        operator = ng.laplacian(scaled, kind)
    except ng.OperatorError as error:
        assert "rescale the mesh" in str(error)
        return
    reference = ng.laplacian(mesh, kind)
    a, b = SCALING.get(kind, (0, 2))
    # Rounding of the scaled coordinates through the formulas: a few hundred eps; Belkin's
    # pairs may cross the cut-off radius, each at most cutoff times the largest weight.
    rtol = 1e3 * np.finfo(float).eps + (reference.parameters.get("cutoff", 0.0))
    for name, power in (("stiffness", a), ("mass", b)):
        got = getattr(operator, name) * float(scale) ** -power
        expected = getattr(reference, name)
        assert abs(got - expected).max() <= rtol * abs(expected).max(), name
