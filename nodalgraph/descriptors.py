"""Shape descriptors from a spectrum, and the distances between them.

One function makes every kind, ``describe(mesh_or_spectrum, kind, **parameters)``, and one
compares two of a kind, ``descriptor_distance(a, b)``. A `Descriptor` is a plain value: its kind,
its parameters (numbers and strings), a few read-only arrays and the library version, so that an
index can store it as JSON and arrays, never as a pickle.

Every kind is invariant to rigid motions, uniform scaling and the numbering of vertices and
faces, and indifferent to the arbitrary sign of each eigenfunction: the spectral kinds use only
``lambda * area`` and ``area * phi**2``; the nodal kinds use nodal domains, whose counts, areas and
adjacency do not change when a function changes sign.

The kinds
---------
``shape_dna``
    Reuter, Wolter and Peinecke 2006: the first eigenvalues, scaled by the surface area, each
    divided by its index (Weyl's law, ``lambda_i ~ 4 pi i / area``, makes them comparable),
    Euclidean distance.
``hks``
    Sun, Ovsjanikov and Guibas 2009: the heat kernel signature ``sum_i exp(-lambda_i t)
    phi_i(x)^2`` divided by the heat trace ``sum_i exp(-lambda_i t)``, at log-spaced times that
    scale with the area, each time summarised by an area-weighted histogram of its logarithm;
    chi-squared distance averaged over the times.
``wks``
    Aubry, Schlickewei and Cremers 2011: the wave kernel signature, ``sum_i phi_i(x)^2
    exp(-(e - log lambda_i)^2 / 2 sigma^2)`` normalised by ``sum_i exp(-(e - log lambda_i)^2 / 2
    sigma^2)``, at log-spaced energies, summarised like `hks`.
``nodal_counts``
    The number of nodal domains of each eigenfunction, divided by its index (the Courant ratio
    of Reuter et al. 2009, Section 5), pooled over eigenvalue bands; L1 distance.
``critical_counts``
    The number of critical points of each eigenfunction (`critical_points`), divided by its
    index, pooled over the same bands; L1 distance. The contrast of the paper's Figure 17.
``nodal_graph``
    The decomposition graphs G_i of the paper's Section 5, see `describe`.
``fusion``
    Several kinds at once; the distance is the weighted sum of the members' distances, each
    divided by a fixed typical value (the median of that kind's distances over the built-in
    synthetic collection), so that no member dominates by its units.
"""

from __future__ import annotations

import math
import sys
import weakref
from collections.abc import Mapping
from dataclasses import dataclass, field
from numbers import Integral, Real
from types import MappingProxyType

import numpy as np

from .eigen import Spectrum, eigensolve
from .errors import DescriptorError
from .mesh import Mesh
from .nodal import EIGENVECTOR_ZERO
from .operators import laplacian, operator_kinds
from .perturb import simplify

__all__ = [
    "DESCRIPTOR_KINDS",
    "DISTANCE_ARRAYS",
    "DISTANCE_METRICS",
    "Descriptor",
    "DescriptorError",
    "describe",
    "descriptor_distance",
    "descriptor_distances",
    "distance_features",
    "feature_distances",
]


@dataclass(frozen=True, eq=False)
class Descriptor:
    """A shape descriptor: what it is, how it was made, and its numbers.

    Attributes
    ----------
    kind : str
        One of `DESCRIPTOR_KINDS`.
    parameters : Mapping
        Every parameter that shaped the numbers (the defaults included), as plain numbers,
        strings and tuples; read-only. Two descriptors are comparable when their kinds and
        parameters are equal.
    arrays : Mapping of str to ndarray
        The numbers, read-only float64 arrays.
    version : str
        The nodalgraph version that made it.
    members : tuple of Descriptor
        For ``fusion``: the member descriptors, in the order of ``parameters["kinds"]``;
        empty otherwise.
    """

    kind: str
    parameters: Mapping
    arrays: Mapping
    version: str
    members: tuple = field(default=())

    def __post_init__(self) -> None:
        where = "Descriptor"
        if not isinstance(self.kind, str) or self.kind not in DESCRIPTOR_KINDS:
            raise DescriptorError(
                f"{where}: unknown kind {self.kind!r}; one of {', '.join(DESCRIPTOR_KINDS)}"
            )
        if not isinstance(self.parameters, Mapping) or not isinstance(self.arrays, Mapping):
            raise DescriptorError(f"{where}: parameters and arrays must be mappings")
        if not isinstance(self.version, str):
            raise DescriptorError(f"{where}: version must be a string, got {self.version!r}")
        arrays = {}
        for name, value in dict(self.arrays).items():
            try:
                array = np.array(value, dtype=np.float64)
            except (TypeError, ValueError, OverflowError) as error:
                raise DescriptorError(f"{where}: array {name!r} is not numeric ({error})") from None
            if not np.all(np.isfinite(array)):
                raise DescriptorError(f"{where}: array {name!r} holds NaN or infinite values")
            if array.size and np.abs(array).max() > MAX_VALUE:
                raise DescriptorError(
                    f"{where}: array {name!r} holds values beyond {MAX_VALUE:g} in magnitude, "
                    "which no descriptor makes"
                )
            array.flags.writeable = False
            arrays[str(name)] = array
        object.__setattr__(self, "arrays", MappingProxyType(arrays))
        object.__setattr__(self, "parameters", MappingProxyType(dict(self.parameters)))
        if isinstance(self.members, (str, bytes, Mapping)) or not hasattr(self.members, "__iter__"):
            raise DescriptorError(f"{where}: members must be a sequence of Descriptor")
        object.__setattr__(self, "members", tuple(self.members))
        _check_consistent(self)

    def to_dict(self) -> dict:
        """A JSON-ready dict (arrays as nested lists of floats) that `from_dict` reads back."""
        return {
            "kind": self.kind,
            "parameters": {key: _plain(value) for key, value in self.parameters.items()},
            "arrays": {name: array.tolist() for name, array in self.arrays.items()},
            "version": self.version,
            "members": [member.to_dict() for member in self.members],
        }

    @classmethod
    def from_dict(cls, data: Mapping) -> Descriptor:
        """The descriptor of a `to_dict` result.

        Raises
        ------
        DescriptorError
            If `data` lacks a field or holds something else than numbers where arrays belong.
        """
        return _from_dict(data, "Descriptor.from_dict: descriptor")

    def __repr__(self) -> str:
        shapes = ", ".join(f"{name}{tuple(array.shape)}" for name, array in self.arrays.items())
        return f"Descriptor({self.kind!r}, {shapes or 'members=' + str(len(self.members))})"


def _plain(value):
    return list(value) if isinstance(value, tuple) else value


#: The largest magnitude a descriptor's number may have: far above any a kind makes (histogram
#: shares, band means, scaled eigenvalues of a few thousand), far below where a distance
#: overflows.
MAX_VALUE = 1e150


def _holds_bool(value, depth: int = 0) -> bool:
    """Whether a nested list of JSON numbers holds a boolean, which numpy would read as 0 or 1."""
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, list) and depth < 4:
        return any(_holds_bool(item, depth + 1) for item in value)
    return False


def _from_dict(data, path: str, depth: int = 0) -> Descriptor:
    if not isinstance(data, Mapping):
        raise DescriptorError(f"{path}: expected a mapping, got {type(data).__name__}")
    if depth > 1:
        raise DescriptorError(f"{path}: a fusion's members are single kinds, not fusions")
    missing = [key for key in ("kind", "parameters", "arrays", "version") if key not in data]
    if missing:
        raise DescriptorError(f"{path}: missing field(s) {missing}")
    for key in ("parameters", "arrays"):
        if not isinstance(data[key], Mapping):
            raise DescriptorError(
                f"{path}: {key} must be a mapping, got {type(data[key]).__name__}"
            )
    members = data.get("members", [])
    if not isinstance(members, list):
        raise DescriptorError(f"{path}: members must be a list, got {type(members).__name__}")
    for name, value in data["arrays"].items():
        if _holds_bool(value):
            raise DescriptorError(f"{path}: array {name!r} holds true/false, not numbers")
    parameters = {
        key: tuple(value) if isinstance(value, list) else value
        for key, value in data["parameters"].items()
    }
    made = tuple(
        _from_dict(member, f"{path}.members[{i}]", depth + 1) for i, member in enumerate(members)
    )
    try:
        return Descriptor(data["kind"], parameters, data["arrays"], data["version"], made)
    except DescriptorError as error:
        raise DescriptorError(f"{path}: {str(error).removeprefix('Descriptor: ')}") from None


def _check_consistent(descriptor: Descriptor) -> None:
    """The parameters are a valid set for the kind, and the arrays those parameters make."""
    where = "Descriptor"
    kind, parameters = descriptor.kind, dict(descriptor.parameters)
    stage = {name: parameters.pop(name, "missing") for name in MESH_DEFAULTS}
    if not isinstance(stage["operator"], str) or stage["operator"] not in operator_kinds():
        raise DescriptorError(
            f"{where}: parameter operator={stage['operator']!r} is not an operator kind"
        )
    if stage["max_vertices"] is not None:
        _check_int(where, "max_vertices", stage["max_vertices"], 100)
    if kind == "fusion":
        chosen = _fusion_parameters(where, parameters)
        if dict(chosen) != parameters or descriptor.arrays:
            raise DescriptorError(f"{where}: a fusion has parameters kinds and weights, no arrays")
        kinds = tuple(member.kind for member in descriptor.members)
        if kinds != chosen["kinds"]:
            raise DescriptorError(
                f"{where}: the members' kinds {kinds} are not parameters['kinds'] {chosen['kinds']}"
            )
        return
    if descriptor.members:
        raise DescriptorError(f"{where}: only a fusion has members, not a {kind!r} descriptor")
    chosen = _kind_parameters(where, kind, parameters)
    if set(parameters) != set(chosen):
        missing = sorted(set(chosen) - set(parameters))
        raise DescriptorError(f"{where}: {kind!r} parameters lack {', '.join(missing)}")
    expected = _shapes(kind, chosen)
    shapes = {name: array.shape for name, array in descriptor.arrays.items()}
    if shapes != expected:
        raise DescriptorError(
            f"{where}: a {kind!r} descriptor with these parameters has arrays {expected}, "
            f"got {shapes}"
        )


def _shapes(kind: str, p: dict) -> dict:
    """The arrays `describe` makes for a kind and its parameters: names and shapes."""
    if kind == "shape_dna":
        return {"values": (p["n_eigenvalues"],)}
    if kind == "hks":
        return {"histograms": (p["n_times"], p["n_bins"])}
    if kind == "wks":
        return {"histograms": (p["n_energies"], p["n_bins"])}
    if kind == "nodal_graph":
        return {
            "bands": (p["bands"], len(GRAPH_STATISTICS)),
            "n_domains": (p["k"],),
            "scaled_eigenvalues": (p["k"],),
        }
    return {"bands": (p["bands"],), "counts": (p["k"],)}


# ----------------------------------------------------------------------------------------------
# Parameters


#: The defaults of the spectrum stage when `describe` starts from a mesh. Meshes above 5,000
#: vertices are simplified to 5,000 first: on the SHREC'07 dev set the retrieval quality is the
#: same as at full resolution (first tier 0.667 against 0.666 for ``nodal_graph``, 0.677 against
#: 0.679 for the default fusion) for about half the time on its 15,000-vertex models
#: (`benchmarks/README.md`, "Descriptors").
MESH_DEFAULTS = MappingProxyType({"operator": "fem_linear", "max_vertices": 5000})


def _check_int(where: str, name: str, value, low: int, high: int | None = None) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Integral):
        raise DescriptorError(f"{where}: {name} must be an integer, got {value!r}")
    value = int(value)
    if value < low or (high is not None and value > high):
        bounds = f"in {low}..{high}" if high is not None else f">= {low}"
        raise DescriptorError(f"{where}: {name} must be {bounds}, got {value}")
    return value


def _check_positive(where: str, name: str, value) -> float:
    """A real parameter as a float: finite and at least the smallest normal float. A subnormal
    one is refused with 0: it holds a few bits at most, and its products underflow to 0 (a
    fusion weight of 5e-324 made every distance 0)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real):
        raise DescriptorError(f"{where}: {name} must be a number, got {value!r}")
    try:
        number = float(value)
    except OverflowError:  # an int beyond float's range
        number = math.inf
    if not (math.isfinite(number) and number >= sys.float_info.min):
        raise DescriptorError(
            f"{where}: {name} must be finite and > 0 (a normal float, at least "
            f"{sys.float_info.min!r}), got {value!r}"
        )
    return number


# ----------------------------------------------------------------------------------------------
# What every kind reads from a spectrum


@dataclass(frozen=True)
class _Modes:
    """The non-constant eigenpairs of a spectrum in scale-free units.

    ``scaled`` is ``lambda * area`` (dimensionless); ``squares`` is ``area * phi**2`` per DOF
    (dimensionless, area-weighted mean 1); ``weights`` the DOF areas over the total area (the
    barycentric areas of the mesh the DOFs span: positive, summing to 1); ``indices`` the
    1-based eigenfunction indices.
    """

    scaled: np.ndarray
    squares: np.ndarray
    weights: np.ndarray
    indices: np.ndarray
    n_constant: int
    constant_squares: np.ndarray


class _Source:
    """The spectrum a `describe` call reads, with what its kinds share (the modes, the
    eigenspace functions, the decomposition graphs), computed once per call."""

    def __init__(self, spectrum: Spectrum):
        self.spectrum = spectrum
        self.memo: dict = {}

    def shared(self, key, make):
        if key not in self.memo:
            self.memo[key] = make()
        return self.memo[key]


def _constant_count(spectrum: Spectrum) -> int:
    """How many leading eigenpairs are the constants: one per component on which a constant is
    admissible (`nodalgraph.graphs.default_indices`, the same count the graphs use). Counting
    components instead of thresholding the eigenvalues keeps a long, thin component (with a
    tiny first positive eigenvalue) in the spectrum."""
    from .graphs import default_indices
    from .nodal import NodalError

    try:
        return int(default_indices(spectrum)[0]) - 1
    except NodalError:  # the spectrum holds the constants alone
        return spectrum.k


def _dof_weights(spectrum: Spectrum) -> np.ndarray:
    from .refine import dof_mesh

    operator = spectrum.operator
    mesh = operator.mesh if operator.order == 1 else dof_mesh(operator)[0]
    corner_areas = np.repeat(mesh.face_areas / 3.0, 3)
    weights = np.bincount(mesh.faces.ravel(), weights=corner_areas, minlength=mesh.n_vertices)
    return weights / weights.sum()


def _modes(source: _Source, k: int, where: str) -> _Modes:
    return source.shared(("modes", k), lambda: _make_modes(source.spectrum, k, where))


def _make_modes(spectrum: Spectrum, k: int, where: str) -> _Modes:
    n_constant = _constant_count(spectrum)
    available = spectrum.k - n_constant
    if available < k:
        raise DescriptorError(
            f"{where}: the parameters need {k} non-constant eigenpairs, the spectrum has "
            f"{available} (k={spectrum.k}, {n_constant} constant); solve with "
            f"k >= {k + n_constant} or lower the parameters"
        )
    area = spectrum.operator.mesh.area
    chosen = slice(n_constant, n_constant + k)
    scaled = np.asarray(spectrum.eigenvalues[chosen]) * area
    if np.any(scaled <= 0):
        raise DescriptorError(
            f"{where}: the spectrum has a non-positive eigenvalue beyond the "
            f"{n_constant} constant one(s); descriptors need a Laplacian spectrum"
        )
    squares = np.asarray(spectrum.eigenvectors[:, chosen]) ** 2 * area
    indices = np.arange(n_constant + 1, n_constant + k + 1)
    constants = np.asarray(spectrum.eigenvectors[:, :n_constant])
    constant_squares = (constants**2).sum(axis=1) * area
    return _Modes(scaled, squares, _dof_weights(spectrum), indices, n_constant, constant_squares)


def _histograms(values: np.ndarray, weights: np.ndarray, low: float, high: float, bins: int):
    """Area-weighted histograms of each column of `values` on ``[low, high]``, values outside
    clipped into the end bins; each histogram sums to 1."""
    position = np.floor((values - low) / (high - low) * bins).astype(np.int64)
    np.clip(position, 0, bins - 1, out=position)
    n_columns = values.shape[1]
    flat = position + bins * np.arange(n_columns)[None, :]
    counts = np.bincount(
        flat.ravel(), weights=np.repeat(weights, n_columns), minlength=bins * n_columns
    )
    return counts.reshape(n_columns, bins)


def _soft_bands(scaled: np.ndarray, values: np.ndarray, bands: int, k: int) -> np.ndarray:
    """Pool per-eigenfunction `values` (n, m) into `bands` soft eigenvalue bands.

    Band centres are evenly spaced in ``log(lambda * area)`` between ``log(4 pi)`` and
    ``log(4 pi k)`` (Weyl's law: ``lambda_i * area ~ 4 pi i``), and each eigenfunction weighs
    in a band by a Gaussian of its log-eigenvalue's distance to the centre (width the band
    spacing), normalised per band. The pooled value is thus a continuous function of the
    eigenvalues and does not depend on the order of eigenfunctions with close eigenvalues:
    what a per-index comparison gets wrong when two similar shapes order a near-multiple
    eigenvalue differently.
    """
    low, high = math.log(4 * math.pi), math.log(4 * math.pi * k)
    width = (high - low) / bands
    centres = low + width * (np.arange(bands) + 0.5)
    gauss = np.exp(-0.5 * ((centres[None, :] - np.log(scaled)[:, None]) / width) ** 2)
    gauss /= np.maximum(gauss.sum(axis=0, keepdims=True), np.finfo(float).tiny)
    return gauss.T @ values


# ----------------------------------------------------------------------------------------------
# The spectral kinds


def _shape_dna(source, where, n_eigenvalues):
    modes = _modes(source, n_eigenvalues, where)
    return {"values": modes.scaled / np.arange(1, n_eigenvalues + 1)}


def _hks(source, where, k, n_times, n_bins, log_range):
    modes = _modes(source, k, where)
    # Sun et al. 2009 take t from 4 ln 10 / lambda_max to 4 ln 10 / lambda_2; here the same
    # bounds in Weyl's units (lambda_i area ~ 4 pi i), fixed for every shape so that two shapes
    # are compared at the same scaled times.
    times = np.geomspace(
        4 * math.log(10) / (4 * math.pi * k), 4 * math.log(10) / (4 * math.pi), n_times
    )
    decay = np.exp(-np.outer(modes.scaled, times))  # (k, T)
    # The constant eigenfunctions (lambda = 0) add exp(0) = 1 each to the trace and their
    # squares to the signature (area * phi_1^2 = 1 on a connected surface).
    signature = (modes.squares @ decay + modes.constant_squares[:, None]) / (
        decay.sum(axis=0) + modes.n_constant
    )
    return {
        "histograms": _histograms(np.log(signature), modes.weights, -log_range, log_range, n_bins)
    }


def _wks(source, where, k, n_energies, n_bins, log_range):
    modes = _modes(source, k, where)
    energy = np.log(modes.scaled)
    low, high = math.log(4 * math.pi), math.log(4 * math.pi * k)
    sigma = (high - low) / n_energies
    energies = np.linspace(low + 2 * sigma, high - 2 * sigma, n_energies)
    filters = np.exp(-0.5 * ((energies[None, :] - energy[:, None]) / sigma) ** 2)  # (k, E)
    signature = modes.squares @ filters / np.maximum(filters.sum(axis=0), np.finfo(float).tiny)
    floor = np.exp(-2 * log_range)
    return {
        "histograms": _histograms(
            np.log(np.maximum(signature, floor)), modes.weights, -log_range, log_range, n_bins
        )
    }


# ----------------------------------------------------------------------------------------------
# The nodal kinds

#: The statistics of one decomposition graph G_i that the ``nodal_graph`` kind pools, each
#: unchanged by a sign flip of the eigenfunction (none uses the sign of a node), by rigid
#: motions, uniform scaling and renumbering. They were chosen one by one on half of the SHREC'07
#: dev set (`benchmarks/README.md`, "Descriptors"); the variants that lost are listed there.
GRAPH_STATISTICS = (
    "courant_ratio",  # n_domains / i: how far below Courant's bound i (Reuter et al. 2009, Fig. 9)
    "leaf_fraction",  # nodes of degree 1: domains cut off by one nodal line (protrusions, ends)
    "path_fraction",  # nodes of degree 2: bands along an elongated part
    "branch_fraction",  # nodes of degree >= 3: domains where parts meet
    "area_evenness",  # exp(entropy of the area fractions) / n_domains, 1 when the areas are equal
    "largest_area",  # the largest area fraction
    "smallest_area",  # n_domains times the smallest area fraction, 1 when the areas are equal
    "non_disc_fraction",  # domains whose Euler characteristic is not 1 (annuli, handles, pants)
    "nodal_length",  # nodal length / (area sqrt(lambda)): Yau's conjecture makes it O(1)
    "diameter",  # the graph's diameter over n_domains - 1: 1 for a path, small for a star
)


def _diameter(graph) -> int:
    """The longest shortest path between two nodes of one component (breadth-first search in
    scipy's csgraph: networkx's eccentricities in Python cost more than the nodal domains)."""
    import scipy.sparse
    import scipy.sparse.csgraph

    n = graph.number_of_nodes()
    edges = np.array(graph.edges(), dtype=np.int64).reshape(-1, 2)
    if n < 2 or edges.size == 0:
        return 0
    matrix = scipy.sparse.coo_matrix(
        (np.ones(len(edges)), (edges[:, 0], edges[:, 1])), (n, n)
    ).tocsr()
    lengths = scipy.sparse.csgraph.shortest_path(matrix, directed=False, unweighted=True)
    return int(lengths[np.isfinite(lengths)].max())


def _graph_statistics(graph, index: int, eigenvalue: float, area: float) -> np.ndarray:
    """`GRAPH_STATISTICS` of the decomposition graph of eigenfunction `index`."""
    n = graph.number_of_nodes()
    degrees = np.array([degree for _, degree in graph.degree()], dtype=np.float64)
    fractions = np.array([data["area_fraction"] for _, data in graph.nodes(data=True)])
    fractions = fractions / fractions.sum()
    entropy = -float(np.sum(fractions * np.log(np.maximum(fractions, np.finfo(float).tiny))))
    euler = np.array([data["euler_characteristic"] for _, data in graph.nodes(data=True)])
    diameter = _diameter(graph)
    return np.array(
        [
            n / index,
            np.mean(degrees == 1),
            np.mean(degrees == 2),
            np.mean(degrees >= 3),
            math.exp(entropy) / n,
            fractions.max(),
            fractions.min() * n,
            np.mean(euler != 1),
            graph.graph["nodal_length"] / (area * math.sqrt(eigenvalue)),
            diameter / max(n - 1, 1),
        ]
    )


#: Typical spread of each of `GRAPH_STATISTICS` (its standard deviation over the soft bands of
#: the built-in synthetic collection, ``synthetic_collection(5, random_state=0)``, default
#: parameters), the units in which the ``nodal_graph`` distance adds them up. Made by
#: ``python benchmarks/reference_scales.py``; fixed, so that a distance does not depend on the
#: collection it is computed in.
GRAPH_STATISTIC_SCALES = {
    "courant_ratio": 0.265172,
    "leaf_fraction": 0.168005,
    "path_fraction": 0.147561,
    "branch_fraction": 0.0799062,
    "area_evenness": 0.133463,
    "largest_area": 0.0704533,
    "smallest_area": 0.255411,
    "non_disc_fraction": 0.261943,
    "nodal_length": 0.0156171,
    "diameter": 0.175592,
}


#: Eigenvalues whose relative gap is below this fraction form one eigenspace for the nodal
#: kinds: a multiple eigenvalue, split by rounding or by a nearly symmetric mesh.
EIGENSPACE_GAP = 1e-3


def _eigenspace_functions(spectrum: Spectrum, modes: _Modes, gap: float) -> np.ndarray:
    """The eigenfunctions of `modes`, with every eigenspace given by functions of its own.

    The basis an eigensolver returns for a multiple eigenvalue is arbitrary: another mesh
    numbering, or a rotated copy of the shape, gives another rotation of it, and the nodal
    domains of its members change. Here each cluster of ``m`` eigenvalues closer than `gap`
    (relative) is replaced by ``m`` reproducing kernels of its eigenspace,
    ``K(x, p) = sum_{i in C} phi_i(x) phi_i(p)``, which depend on the eigenspace and the point
    ``p`` only, not on its basis. The points are the pivots of column-pivoted QR of the
    cluster's values (Businger and Golub 1965): the DOF where the kernel is largest, then each
    next one where it is largest once the kernels before are projected out — also independent
    of the basis. On a sphere every such kernel is a zonal harmonic, whose nodal domains are
    ``l + 1`` bands around its point wherever the point lies; on a shape that is nearly
    symmetric, a kernel moves continuously with its point where an arbitrary basis jumps. A
    simple eigenvalue keeps its eigenfunction (up to sign and scale).

    Returns
    -------
    ndarray, shape (n_dofs, k)
    """
    import scipy.linalg

    chosen = slice(modes.n_constant, modes.n_constant + modes.scaled.size)
    functions = np.array(spectrum.eigenvectors[:, chosen])
    split = np.flatnonzero(np.diff(modes.scaled) > gap * modes.scaled[1:]) + 1
    for start, stop in zip(np.r_[0, split], np.r_[split, modes.scaled.size], strict=True):
        if stop - start > 1:
            block = functions[:, start:stop]
            pivots = scipy.linalg.qr(block.T, mode="r", pivoting=True)[1][: stop - start]
            functions[:, start:stop] = block @ block[pivots].T
    # As `nodal_domains` does for an eigenfunction: values below sqrt(eps) of the largest are
    # the exact zeros they stand for (a function odd under a symmetry of the mesh, or an
    # eigenfunction of one component of the mesh, rounding on the others).
    largest = np.abs(functions).max(axis=0, keepdims=True)
    functions[np.abs(functions) <= EIGENVECTOR_ZERO * largest] = 0.0
    return functions


def _functions(source: _Source, modes: _Modes) -> np.ndarray:
    key = ("functions", modes.scaled.size)
    return source.shared(key, lambda: _eigenspace_functions(source.spectrum, modes, EIGENSPACE_GAP))


# The decomposition graphs of a spectrum's first k eigenspace functions, by spectrum (weakly:
# they go with it) and k. They cost most of a nodal descriptor (a nodal decomposition per
# eigenfunction) and are the same for every describe call on that spectrum: the nodal kinds
# asked one by one, or a fusion after its members. Small (a few nodes a graph, frozen), unlike
# the per-DOF arrays, which are kept for one call only.
_GRAPHS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _nodal_graphs(source: _Source, modes: _Modes) -> list:
    from .graphs import decomposition_graph
    from .nodal import nodal_domains

    def make():
        by_k = _GRAPHS.setdefault(source.spectrum, {})
        k = modes.scaled.size
        if k not in by_k:
            operator = source.spectrum.operator
            by_k[k] = tuple(
                decomposition_graph(nodal_domains(operator, values=function))
                for function in _functions(source, modes).T
            )
        return by_k[k]

    return source.shared(("graphs", modes.scaled.size), make)


def _nodal_graph(source, where, k, bands):
    modes = _modes(source, k, where)
    area = source.spectrum.operator.mesh.area
    graphs = _nodal_graphs(source, modes)
    statistics = np.array(
        [
            _graph_statistics(graph, int(index), float(scaled / area), area)
            for graph, index, scaled in zip(graphs, modes.indices, modes.scaled, strict=True)
        ]
    )
    return {
        "bands": _soft_bands(modes.scaled, statistics, bands, k),
        "n_domains": statistics[:, 0] * modes.indices,
        "scaled_eigenvalues": modes.scaled,
    }


def _nodal_counts(source, where, k, bands):
    modes = _modes(source, k, where)
    counts = np.array([graph.number_of_nodes() for graph in _nodal_graphs(source, modes)])
    ratios = (counts / modes.indices)[:, None]
    return {"bands": _soft_bands(modes.scaled, ratios, bands, k)[:, 0], "counts": counts}


def _critical_counts(source, where, k, bands):
    from .critical import critical_points

    modes = _modes(source, k, where)
    operator = source.spectrum.operator
    counts = np.array(
        [critical_points(operator, function).n_critical for function in _functions(source, modes).T]
    )
    ratios = (counts / modes.indices)[:, None]
    return {"bands": _soft_bands(modes.scaled, ratios, bands, k)[:, 0], "counts": counts}


# ----------------------------------------------------------------------------------------------
# Registry


@dataclass(frozen=True)
class _Kind:
    compute: object  # (_Source, where, **parameters) -> dict of arrays
    defaults: Mapping
    needs: object  # parameters -> non-constant eigenpairs needed


#: The default members of ``fusion``, and their weights: the decomposition graphs weigh as much
#: as the three spectral descriptors together, so that what the graphs carry and what the
#: eigenvalues carry count equally (the paper's question is whether the graphs add to the
#: spectra). Not fitted: `benchmarks/README.md` lists the other weights measured.
FUSION_KINDS = ("nodal_graph", "shape_dna", "hks", "wks")
FUSION_WEIGHTS = (3.0, 1.0, 1.0, 1.0)

#: The median distance between two models of the built-in synthetic collection
#: (``synthetic_collection(5, random_state=0)``) for each kind with its default parameters: the
#: unit in which ``fusion`` adds the members' distances. Made by
#: ``python benchmarks/reference_scales.py``.
REFERENCE_MEDIANS = {
    "shape_dna": 16.526,
    "hks": 0.164866,
    "wks": 0.147387,
    "nodal_counts": 1.11688,
    "critical_counts": 4.95091,
    "nodal_graph": 93.1602,
}


def _needs_k(parameters) -> int:
    return parameters["k"]


_KINDS: dict[str, _Kind] = {
    "shape_dna": _Kind(_shape_dna, {"n_eigenvalues": 50}, lambda p: p["n_eigenvalues"]),
    "hks": _Kind(
        _hks,
        {"k": 100, "n_times": 16, "n_bins": 16, "log_range": 2.0},
        _needs_k,
    ),
    "wks": _Kind(
        _wks,
        {"k": 100, "n_energies": 16, "n_bins": 16, "log_range": 3.0},
        _needs_k,
    ),
    "nodal_counts": _Kind(_nodal_counts, {"k": 100, "bands": 12}, _needs_k),
    "critical_counts": _Kind(_critical_counts, {"k": 100, "bands": 12}, _needs_k),
    "nodal_graph": _Kind(_nodal_graph, {"k": 100, "bands": 12}, _needs_k),
}

#: Every kind `describe` makes.
DESCRIPTOR_KINDS = (*_KINDS, "fusion")

_LOWEST = {"k": 2, "bands": 1, "n_eigenvalues": 1, "n_times": 1, "n_energies": 1, "n_bins": 2}


def _kind_parameters(where: str, kind: str, given: dict) -> dict:
    defaults = _KINDS[kind].defaults
    unknown = sorted(set(given) - set(defaults))
    if unknown:
        raise DescriptorError(
            f"{where}: unknown parameter(s) {', '.join(unknown)} for kind={kind!r}; "
            f"its parameters are {', '.join(defaults)}"
        )
    parameters = dict(defaults)
    for name, value in given.items():
        if isinstance(defaults[name], int):
            parameters[name] = _check_int(where, name, value, _LOWEST[name], 100_000)
        else:
            parameters[name] = _check_positive(where, name, value)
    return parameters


def _fusion_parameters(where: str, given: dict) -> dict:
    unknown = sorted(set(given) - {"kinds", "weights"})
    if unknown:
        raise DescriptorError(
            f"{where}: unknown parameter(s) {', '.join(unknown)} for kind='fusion'; its "
            f"parameters are kinds and weights (members use their defaults)"
        )
    kinds = given.get("kinds", FUSION_KINDS)
    if not isinstance(kinds, (list, tuple)) or not all(isinstance(kind, str) for kind in kinds):
        raise DescriptorError(f"{where}: kinds must be a sequence of kind names, got {kinds!r}")
    kinds = tuple(kinds)
    wrong = [kind for kind in kinds if kind not in _KINDS]
    if not kinds or wrong or len(set(kinds)) != len(kinds):
        raise DescriptorError(
            f"{where}: kinds must name distinct kinds among {', '.join(_KINDS)}, got {kinds!r}"
        )
    if "weights" in given:
        if not isinstance(given["weights"], (list, tuple)):
            raise DescriptorError(f"{where}: weights must be a sequence of numbers")
        weights = tuple(_check_positive(where, "weights", w) for w in given["weights"])
    elif kinds == FUSION_KINDS:
        weights = FUSION_WEIGHTS
    else:
        weights = (1.0,) * len(kinds)
    if len(weights) != len(kinds):
        raise DescriptorError(
            f"{where}: weights has {len(weights)} entries for {len(kinds)} kinds; give one each"
        )
    return {"kinds": kinds, "weights": weights}


def _version() -> str:
    from . import __version__

    return __version__


def describe(source, kind: str = "nodal_graph", **parameters) -> Descriptor:
    """A shape descriptor of a mesh or of a spectrum.

    From a `Mesh`, everything is done with the defaults below: the mesh is simplified when it
    has more than ``max_vertices`` vertices (quadric edge collapse, `nodalgraph.simplify`: the
    first nodal domains survive it, Reuter et al. 2009, Figure 14), the ``operator`` is built
    (linear FEM by default) and as many eigenpairs are solved as the kind needs, plus one per
    component for the constants. The trade-off between time and retrieval quality of these
    choices is measured in `benchmarks/README.md`, "Descriptors". From a `Spectrum`, its
    eigenpairs are used as they are (the first ``k`` after the constants).

    The ``nodal_graph`` kind (the decomposition graphs G_i of Reuter et al. 2009, Section 5):
    for each eigenfunction ``i`` after the constants, `GRAPH_STATISTICS` of its graph G_i
    (`nodalgraph.graph_sequence`): how far below Courant's bound the domain count is, the shares
    of leaves, path nodes and branch nodes, how evenly the area is shared, the domains that are
    not discs, the nodal length, the diameter. Eigenfunctions are not compared index by index —
    two similar shapes may order a near-multiple eigenvalue differently, or return another basis
    of its eigenspace — but pooled into soft eigenvalue bands: ``bands`` Gaussian windows evenly
    spaced in ``log(lambda * area)``, each statistic averaged with the window's weights, which
    change continuously with the eigenvalues and do not see the order within a band. The
    distance is the L1 distance of the pooled statistics, each in units of its typical spread
    (`GRAPH_STATISTIC_SCALES`).

    Parameters
    ----------
    source : Mesh or Spectrum
    kind : str
        One of `DESCRIPTOR_KINDS`.
    **parameters
        The kind's parameters (``k``: eigenfunctions after the constants, ``bands``,
        ``n_eigenvalues`` for ``shape_dna``, ``n_times``/``n_energies``, ``n_bins`` and
        ``log_range`` for ``hks``/``wks``; ``kinds`` and ``weights`` for ``fusion``) and, from a
        mesh, ``operator`` (an `operator_kinds` name, default ``"fem_linear"``) and
        ``max_vertices`` (default 5,000; None never simplifies).

    Returns
    -------
    Descriptor

    Raises
    ------
    DescriptorError
        Unknown kind or parameter, a bad parameter value, a spectrum with fewer eigenpairs than
        the parameters need. Errors of the mesh, operator and solver stages pass through.
    """
    where = "describe"
    if kind not in DESCRIPTOR_KINDS:
        raise DescriptorError(
            f"{where}: unknown kind {kind!r}; one of {', '.join(DESCRIPTOR_KINDS)}"
        )
    stage = {name: parameters.pop(name) for name in MESH_DEFAULTS if name in parameters}
    if kind == "fusion":
        chosen = _fusion_parameters(where, parameters)
        members = [(name, _kind_parameters(where, name, {})) for name in chosen["kinds"]]
    else:
        chosen = _kind_parameters(where, kind, parameters)
        members = [(kind, chosen)]
    if isinstance(source, Mesh):
        spectrum, max_vertices = _solve(where, source, stage, members)
    elif isinstance(source, Spectrum):
        if stage:
            raise DescriptorError(
                f"{where}: {', '.join(stage)} apply to a mesh; a spectrum is used as it is"
            )
        spectrum, max_vertices = source, None
    else:
        raise DescriptorError(
            f"{where}: source must be a nodalgraph Mesh or Spectrum, got {type(source).__name__}"
        )
    recorded = {"operator": spectrum.operator.kind, "max_vertices": max_vertices}
    version = _version()
    shared = _Source(spectrum)
    made = [
        Descriptor(
            name, {**recorded, **values}, _KINDS[name].compute(shared, where, **values), version
        )
        for name, values in members
    ]
    if kind != "fusion":
        return made[0]
    return Descriptor("fusion", {**recorded, **chosen}, {}, version, tuple(made))


def _solve(where: str, mesh: Mesh, stage: dict, members) -> tuple[Spectrum, int | None]:
    operator = stage.get("operator", MESH_DEFAULTS["operator"])
    if not isinstance(operator, str) or operator not in operator_kinds():
        raise DescriptorError(
            f"{where}: operator must be one of {', '.join(operator_kinds())}, got {operator!r}"
        )
    max_vertices = stage.get("max_vertices", MESH_DEFAULTS["max_vertices"])
    if max_vertices is not None:
        max_vertices = _check_int(where, "max_vertices", max_vertices, 100)
        if mesh.n_vertices > max_vertices:
            mesh = _simplified(mesh, max_vertices)
    needed = max(_KINDS[name].needs(values) for name, values in members)
    built = laplacian(mesh, operator)
    spectrum = eigensolve(built, k=needed + mesh.n_components)
    return spectrum, max_vertices


#: fast-simplification's aggressiveness, tried in turn: its default 7 leaves non-manifold edges
#: on some real meshes (three of the six Sumner cats at 3,000 vertices) where 3 and 1.5 do not.
SIMPLIFY_AGGRESSIVENESS = (3.0, 1.5)


def _simplified(mesh: Mesh, max_vertices: int) -> Mesh:
    """`mesh` decimated to `max_vertices`, or `mesh` itself when no decimation keeps it a valid
    mesh of the same topology (then the descriptor is of the full mesh: slower, not worse)."""
    from .errors import MeshError

    for aggressiveness in SIMPLIFY_AGGRESSIVENESS:
        try:
            return simplify(mesh, max_vertices, aggressiveness)
        except MeshError:
            continue
    return mesh


def descriptor_distance(first: Descriptor, second: Descriptor) -> float:
    """The distance between two descriptors of the same kind and parameters.

    ``shape_dna``: Euclidean; ``hks``, ``wks``: chi-squared of the histograms, averaged over
    times or energies; ``nodal_counts``, ``critical_counts``: L1 over the bands;
    ``nodal_graph``: L1 of the pooled statistics in units of `GRAPH_STATISTIC_SCALES`;
    ``fusion``: ``sum_m w_m d_m / median_m`` with the members' distances ``d_m``, the
    ``weights`` ``w_m`` and the `REFERENCE_MEDIANS`. Symmetric, zero for equal descriptors.

    Raises
    ------
    DescriptorError
        If either is not a `Descriptor`, or their kinds or parameters differ.
    """
    where = "descriptor_distance"
    for name, value in (("first", first), ("second", second)):
        if not isinstance(value, Descriptor):
            raise DescriptorError(
                f"{where}: {name} must be a Descriptor (from describe), got {type(value).__name__}"
            )
    _check_comparable(where, first, second)
    return float(_distance_matrix([first], [second])[0, 0])


def _check_comparable(where: str, first: Descriptor, second: Descriptor) -> None:
    if first.kind != second.kind:
        raise DescriptorError(
            f"{where}: descriptors of different kinds ({first.kind!r}, {second.kind!r}) "
            "cannot be compared"
        )
    if dict(first.parameters) != dict(second.parameters):
        differ = sorted(
            key
            for key in set(first.parameters) | set(second.parameters)
            if first.parameters.get(key) != second.parameters.get(key)
        )
        raise DescriptorError(
            f"{where}: the two {first.kind!r} descriptors were made with different parameters "
            f"({', '.join(differ)}); describe both with the same ones"
        )


def descriptor_distances(descriptors, others=None) -> np.ndarray:
    """All distances between two lists of descriptors of one kind and parameters, at once.

    The matrix of `descriptor_distance` for every pair, computed kind by kind over stacked
    arrays (`scipy.spatial.distance.cdist` for the Euclidean and L1 kinds, one row at a time for
    the chi-squared kinds) instead of one call per pair.

    Parameters
    ----------
    descriptors : sequence of Descriptor
        The rows.
    others : sequence of Descriptor, optional
        The columns; `descriptors` again by default.

    Returns
    -------
    ndarray, shape (len(descriptors), len(others))

    Raises
    ------
    DescriptorError
        An empty list, something that is not a `Descriptor`, or kinds or parameters that differ
        anywhere in the two lists.
    """
    where = "descriptor_distances"
    rows = _same_kind(where, "descriptors", descriptors)
    columns = rows if others is None else _same_kind(where, "others", others)
    _check_comparable(where, rows[0], columns[0])
    return _distance_matrix(rows, columns)


def _distance_matrix(rows: list, columns: list) -> np.ndarray:
    """The distances of checked, comparable descriptors: the one implementation of each kind's
    distance (`distance_features` and `feature_distances`), for one pair and for whole
    collections alike."""
    kind = rows[0].kind
    if kind == "fusion":
        weights = rows[0].parameters["weights"]
        return sum(
            weight
            * _distance_matrix([d.members[m] for d in rows], [d.members[m] for d in columns])
            / REFERENCE_MEDIANS[rows[0].members[m].kind]
            for m, weight in enumerate(weights)
        )
    name, parameters = DISTANCE_ARRAYS[kind], rows[0].parameters
    first = distance_features(kind, parameters, np.stack([d.arrays[name].ravel() for d in rows]))
    second = distance_features(
        kind, parameters, np.stack([d.arrays[name].ravel() for d in columns])
    )
    return feature_distances(kind, first, second)


#: The array of a descriptor each kind's distance reads (``fusion`` reads its members').
DISTANCE_ARRAYS = MappingProxyType(
    {
        "shape_dna": "values",
        "hks": "histograms",
        "wks": "histograms",
        "nodal_counts": "bands",
        "critical_counts": "bands",
        "nodal_graph": "bands",
    }
)

#: The metric each kind's distance is over its `distance_features`: ``"euclidean"``,
#: ``"cityblock"`` (L1) or ``"chi_squared"`` (``0.5 * sum (x - y)**2 / (x + y)``, terms with
#: ``x + y = 0`` left out).
DISTANCE_METRICS = MappingProxyType(
    {
        "shape_dna": "euclidean",
        "hks": "chi_squared",
        "wks": "chi_squared",
        "nodal_counts": "cityblock",
        "critical_counts": "cityblock",
        "nodal_graph": "cityblock",
    }
)


def distance_features(kind: str, parameters: Mapping, stacked) -> np.ndarray:
    """Descriptors of one kind as the rows of one matrix, in the units its distance reads.

    Row ``i`` of the result is descriptor ``i``'s array `DISTANCE_ARRAYS` ``[kind]``, flattened
    and scaled so that the kind's distance is plain `DISTANCE_METRICS` ``[kind]`` between rows:
    ``nodal_graph`` divided by `GRAPH_STATISTIC_SCALES`, ``hks`` and ``wks`` by the number of
    times or energies (the chi-squared distance is averaged over them, and is homogeneous of
    degree one), the others unchanged. A retrieval index computes these once for a whole
    collection and compares each query with `feature_distances`: the distances are those of
    `descriptor_distances`, which is made of the same two functions.

    Parameters
    ----------
    kind : str
        One of `DESCRIPTOR_KINDS` but ``fusion`` (whose members are separate kinds).
    parameters : Mapping
        The descriptors' `Descriptor.parameters` (the array shapes follow from them).
    stacked : array_like, shape (n, size)
        Row ``i``: ``descriptors[i].arrays[DISTANCE_ARRAYS[kind]].ravel()``.

    Returns
    -------
    ndarray of float64, shape (n, size)
        A new array.

    Raises
    ------
    DescriptorError
        An unknown kind, parameters that are not the kind's, or `stacked` not a finite numeric
        matrix of the size the parameters make.
    """
    where = "distance_features"
    if not isinstance(kind, str) or kind not in DISTANCE_ARRAYS:
        raise DescriptorError(
            f"{where}: kind must be one of {', '.join(DISTANCE_ARRAYS)} (a fusion's members "
            f"are separate kinds), got {kind!r}"
        )
    if not isinstance(parameters, Mapping):
        raise DescriptorError(f"{where}: parameters must be a Descriptor's parameters mapping")
    given = {key: value for key, value in parameters.items() if key not in MESH_DEFAULTS}
    shape = _shapes(kind, _kind_parameters(where, kind, given))[DISTANCE_ARRAYS[kind]]
    matrix = _finite_matrix(where, "stacked", stacked)
    if matrix.shape[1] != math.prod(shape):
        raise DescriptorError(
            f"{where}: stacked has {matrix.shape[1]} columns; {kind!r} descriptors of these "
            f"parameters have {math.prod(shape)} ({DISTANCE_ARRAYS[kind]!r} of shape {shape})"
        )
    if kind == "nodal_graph":
        scales = np.array([GRAPH_STATISTIC_SCALES[s] for s in GRAPH_STATISTICS])
        return matrix / np.tile(scales, shape[0])
    if kind in ("hks", "wks"):
        return matrix / shape[0]
    return matrix.copy()


#: Entries of the temporaries of one block of the chi-squared distance: small enough to stay in
#: a core's cache (512 KiB), large enough that the loop over blocks costs little.
CHI_SQUARED_BLOCK = 1 << 16


def feature_distances(kind: str, first, second, *, check_finite: bool = True) -> np.ndarray:
    """The distances of `kind` between the rows of two `distance_features` matrices.

    Euclidean and L1 with `scipy.spatial.distance.cdist`; chi-squared one row of `first` at a
    time against blocks of rows of `second` (`CHI_SQUARED_BLOCK` entries), whose sums do not
    depend on the blocks.

    Parameters
    ----------
    kind : str
        As for `distance_features`.
    first : array_like, shape (n, size)
    second : array_like, shape (m, size)
    check_finite : bool
        Check that the matrices hold no NaN or infinity (as SciPy's ``check_finite``): a caller
        that compares many queries with one checked matrix (a retrieval index) skips it.

    Returns
    -------
    ndarray of float64, shape (n, m)

    Raises
    ------
    DescriptorError
        An unknown kind, or matrices that are not numeric, two-dimensional and of one width, or
        (with `check_finite`) not finite.
    """
    import scipy.spatial.distance

    where = "feature_distances"
    if not isinstance(kind, str) or kind not in DISTANCE_METRICS:
        raise DescriptorError(
            f"{where}: kind must be one of {', '.join(DISTANCE_METRICS)}, got {kind!r}"
        )
    first = _finite_matrix(where, "first", first, check_finite)
    second = _finite_matrix(where, "second", second, check_finite)
    if first.shape[1] != second.shape[1]:
        raise DescriptorError(
            f"{where}: first has {first.shape[1]} columns and second {second.shape[1]}; "
            "compare features of one kind and parameters"
        )
    metric = DISTANCE_METRICS[kind]
    if metric != "chi_squared":
        return scipy.spatial.distance.cdist(first, second, metric)
    out = np.empty((len(first), len(second)))
    step = max(1, CHI_SQUARED_BLOCK // max(1, second.shape[1]))
    for i, row in enumerate(first):
        for start in range(0, len(second), step):
            block = second[start : start + step]
            total = row + block
            difference = (row - block) ** 2
            ratio = np.divide(difference, total, out=np.zeros_like(total), where=total > 0)
            out[i, start : start + step] = 0.5 * ratio.sum(axis=1)
    return out


def _finite_matrix(where: str, name: str, value, check_finite: bool = True) -> np.ndarray:
    if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.ndim == 2:
        matrix = value
    else:
        try:
            matrix = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            raise DescriptorError(f"{where}: {name} must be a numeric matrix") from None
        if matrix.ndim != 2 or np.asarray(value).dtype == bool:
            raise DescriptorError(
                f"{where}: {name} must be a numeric matrix (n, size), got shape {matrix.shape}"
            )
    if check_finite and not np.isfinite(matrix).all():
        raise DescriptorError(f"{where}: {name} holds NaN or infinite values")
    return matrix


def _same_kind(where: str, name: str, descriptors) -> list:
    if isinstance(descriptors, Descriptor) or not hasattr(descriptors, "__len__"):
        raise DescriptorError(f"{where}: {name} must be a sequence of Descriptor")
    descriptors = list(descriptors)
    if not descriptors:
        raise DescriptorError(f"{where}: {name} is empty")
    for position, descriptor in enumerate(descriptors):
        if not isinstance(descriptor, Descriptor):
            raise DescriptorError(
                f"{where}: {name}[{position}] is a {type(descriptor).__name__}, not a Descriptor"
            )
        if descriptor.kind != descriptors[0].kind or dict(descriptor.parameters) != dict(
            descriptors[0].parameters
        ):
            raise DescriptorError(
                f"{where}: {name}[{position}] is a {descriptor.kind!r} descriptor with other "
                f"parameters than {name}[0] ({descriptors[0].kind!r}); describe all alike"
            )
    return descriptors
