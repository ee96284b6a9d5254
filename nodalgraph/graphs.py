"""Decomposition graphs of nodal domains, and their sequence over a spectrum (Reuter et al. 2009).

Reuter et al. 2009, Section 5, propose as a multi-scale shape descriptor the sequence of the
decomposition graphs ``G_i = (V_i, E_i)``, ``i = 2..n``: the nodes of ``G_i`` are the nodal
domains of the i-th eigenfunction, its edges join adjacent domains (Figure 16). Here:

- `decomposition_graph` turns one `NodalDecomposition` into a `networkx.Graph` whose nodes and
  edges carry the decomposition's per-domain and per-pair numbers as plain Python values;
- `graph_sequence` does so for the eigenfunctions of a `Spectrum` and returns a `GraphSequence`,
  which is written to and read from JSON (networkx node-link data, exactly, without pickles);
  `nodalgraph.render.render_graph_sequence` draws it over the shape (Figure 16).

Nothing is recomputed: every number is read from the decomposition (`nodalgraph.nodal`), whose
signs, areas and lengths are exact for the piecewise-linear interpolant of the function.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import networkx as nx
import numpy as np

from .eigen import Spectrum
from .errors import NodalError, describe_value
from .nodal import NodalDecomposition, nodal_domains
from .operators.base import operator_kinds
from .output import output_path, written_atomically

__all__ = [
    "GraphSequence",
    "decomposition_graph",
    "default_indices",
    "eigenfunction_domains",
    "graph_sequence",
]

#: How closely the node areas and ``nodal_area`` of a graph read from JSON must sum to the
#: surface area, relative: each area is exact up to the rounding of its face sums (issue 23
#: asks 1e-9 of them), and a hand-edited area is caught beyond it. The lengths of the edges and
#: same-sign contacts, sums of the nodal segments, may exceed ``nodal_length`` by as much.
AREA_TOLERANCE = 1e-9

#: The ``format`` and ``version`` fields of the JSON form of a `GraphSequence`.
FORMAT = "nodalgraph.GraphSequence"
FORMAT_VERSION = 2

# Node attributes: name -> (the decomposition array it comes from, JSON form: "int", "float",
# "point" for a triple of floats).
_NODE_ATTRIBUTES = {
    "sign": ("signs", "int"),
    "area": ("areas", "float"),
    "area_fraction": (None, "float"),
    "centroid": ("centroids", "point"),
    "boundary_length": ("boundary_lengths", "float"),
    "nodal_boundary_length": ("nodal_boundary_lengths", "float"),
    "n_boundary_loops": ("n_boundary_loops", "int"),
    "euler_characteristic": ("euler_characteristics", "int"),
    "extreme_value": ("extreme_values", "float"),
    "extreme_position": ("extreme_positions", "point"),
    "extreme_dof": ("extreme_dofs", "int"),
}
_GRAPH_ATTRIBUTES = (
    "index",
    "eigenvalue",
    "area",
    "nodal_length",
    "nodal_area",
    "point_contacts",
    "same_sign_contacts",
)


def decomposition_graph(decomposition: NodalDecomposition) -> nx.Graph:
    """The decomposition graph of a function's nodal domains (Reuter et al. 2009, Section 5).

    Nodes are the nodal domains, numbered as in the decomposition (``0..n_domains-1``); an edge
    joins two domains that share a nodal line of positive length across which the function
    changes sign. Two domains that touch only at isolated points (zero vertices where nodal lines
    cross, or where a line ends on the mesh boundary) are **not** adjacent: as in the continuous
    definition, a nodal domain is a connected component of ``{f != 0}``, and the sign pattern
    around a crossing of nodal lines makes the diagonal domains touch at a point only. Those
    pairs are kept in the graph attribute ``point_contacts``. Every ``G_i`` is therefore
    bipartite by sign: adjacent domains have opposite signs.

    A function that vanishes along a mesh edge without changing sign across it (``f >= 0`` on
    both sides) separates two domains of the same sign by a zero line that is not a nodal line
    in the continuous sense: an eigenfunction cannot do so (it would vanish with its gradient
    along a curve, hence everywhere, by unique continuation). A piecewise-linear eigenvector can,
    on a coarse mesh: the nodal stage takes values below ``nodal.EIGENVECTOR_ZERO`` of the
    largest as exact zeros (those of a function odd under a symmetry of the mesh), and a mesh
    edge joining two such vertices may have the same sign on both sides (the Dirichlet
    eigenfunctions 7 and 8 of a 6 x 6 grid of the unit square, whose computed basis vanishes at
    5 interior vertices). Such pairs are not edges; they are kept, with the length of the zero
    line they share, in the graph attribute ``same_sign_contacts``.

    Parameters
    ----------
    decomposition : NodalDecomposition
        From `nodalgraph.nodal_domains`, for an eigenfunction or any function.

    Returns
    -------
    networkx.Graph
        Frozen (`networkx.freeze`): nodes and edges cannot be added or removed, as the graph is
        a value describing the decomposition (networkx has no read-only attribute dicts: treat
        the attributes as read-only too). Every attribute is a plain Python ``int``, ``float``,
        ``tuple`` or ``list``, so that ``networkx.node_link_data`` of it is JSON.

        Node attributes (one node a domain ``d``; lengths, areas and positions in the mesh's
        units):

        - ``sign`` : int, +1 for a component of ``{f > 0}``, -1 for ``{f < 0}``.
        - ``area`` : float, the domain's exact area.
        - ``area_fraction`` : float, ``area`` divided by the graph's ``area`` (the surface's).
        - ``centroid`` : tuple of 3 floats, the area-weighted centroid (off the surface in
          general).
        - ``boundary_length`` : float, the perimeter: nodal lines plus mesh boundary in it.
        - ``nodal_boundary_length`` : float, the nodal-line part of the perimeter.
        - ``n_boundary_loops`` : int, connected components of the domain's boundary (0 for a
          domain covering a whole closed component).
        - ``euler_characteristic`` : int, ``V - E + F`` of the domain (``2 - 2g - b``: 1 for a
          disc, 0 for an annulus).
        - ``extreme_value`` : float, the value of largest magnitude in the domain (with its sign).
        - ``extreme_position`` : tuple of 3 floats, where it is taken.
        - ``extreme_dof`` : int, the DOF where it is taken (for P2/P3 operators a DOF of the
          refined mesh, `nodalgraph.dof_mesh`; the vertices come first).

        Edge attributes:

        - ``length`` : float, the length of the nodal line the two domains share.

        Graph attributes:

        - ``index`` : int or None, the eigenfunction's 1-based index (None for a function given
          by values).
        - ``eigenvalue`` : float or None, its eigenvalue (None for a function given by values).
        - ``area`` : float, the total surface area (``mesh.area``).
        - ``nodal_length`` : float, the length of the whole nodal set (`NodalSet.length`).
        - ``nodal_area`` : float, the area where the function is zero on whole triangles; the
          node areas sum to ``area - nodal_area``.
        - ``point_contacts`` : list of (int, int), pairs ``(d, e)``, ``d < e``, of domains that
          touch only at isolated points, sorted.
        - ``same_sign_contacts`` : list of (int, int, float), triples ``(d, e, length)``,
          ``d < e``, sorted, of domains of the same sign that share a zero line of that positive
          length (see above; empty in the generic case).

    Raises
    ------
    NodalError
        `decomposition` is not a `NodalDecomposition`.

    Notes
    -----
    Each nodal segment between two domains of opposite sign adds its length to their edge, each
    segment between two of the same sign to their ``same_sign_contacts`` entry. When the nodal
    set is a set of curves separating domains of opposite sign (the generic case of
    eigenfunctions), the edge lengths sum to ``nodal_length`` and each node's weighted degree is
    its ``nodal_boundary_length``. Zero edges of an exactly vanishing function can border one domain
    only (a mesh-boundary edge under Dirichlet conditions, an edge between a domain and a zero
    triangle, or a slit with the same domain on both sides): they count in ``nodal_length`` and
    in ``nodal_boundary_length`` but join no pair.
    """
    if not isinstance(decomposition, NodalDecomposition):
        raise NodalError(
            "decomposition_graph: decomposition must be a NodalDecomposition "
            f"(ng.nodal_domains(spectrum, i)), got {type(decomposition).__name__}"
        )
    return _graph(decomposition, decomposition.index, decomposition.eigenvalue)


def _graph(decomposition: NodalDecomposition, index, eigenvalue) -> nx.Graph:
    area = float(decomposition.mesh.area)
    columns = {}
    for name, (source, form) in _NODE_ATTRIBUTES.items():
        values = decomposition.areas / area if source is None else getattr(decomposition, source)
        values = values.tolist()  # plain Python ints and floats, at C speed
        columns[name] = [tuple(p) for p in values] if form == "point" else values
    graph = nx.Graph(
        index=index,
        eigenvalue=eigenvalue,
        area=area,
        nodal_length=float(decomposition.nodal_set.length),
        nodal_area=float(decomposition.nodal_area),
        point_contacts=[tuple(pair) for pair in decomposition.point_contacts.tolist()],
        same_sign_contacts=[],
    )
    names = list(columns)
    rows = zip(*(columns[name] for name in names), strict=True)
    graph.add_nodes_from((d, dict(zip(names, row, strict=True))) for d, row in enumerate(rows))
    signs = decomposition.signs.tolist()
    pairs = decomposition.adjacency.tolist()
    lengths = decomposition.adjacency_lengths.tolist()
    for (d, e), length in zip(pairs, lengths, strict=True):
        if signs[d] != signs[e]:
            graph.add_edge(d, e, length=length)
        else:
            graph.graph["same_sign_contacts"].append((d, e, length))
    return nx.freeze(graph)


# ---------------------------------------------------------------------------------------------
# The sequence over a spectrum.


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class GraphSequence:
    """The decomposition graphs ``G_i`` of the eigenfunctions of a spectrum (Section 5).

    Attributes
    ----------
    indices : ndarray of int64, shape (n,)
        The 1-based eigenfunction indices, read-only.
    eigenvalues : ndarray of float64, shape (n,)
        ``lambda_i`` of each index, read-only.
    graphs : tuple of networkx.Graph
        ``G_i`` of each index, frozen, with the attributes of `decomposition_graph`.
    area : float
        The surface area of the mesh.
    operator_kind : str
        The kind of the operator the spectrum was computed with (`nodalgraph.operator_kinds`).

    Notes
    -----
    ``len(seq)`` is the number of graphs, iteration runs over the graphs, ``seq.graph(i)`` is
    ``G_i`` by eigenfunction index. The JSON form (`to_json`, `from_json`) round-trips exactly.
    """

    indices: np.ndarray
    eigenvalues: np.ndarray
    graphs: tuple
    area: float
    operator_kind: str

    def __post_init__(self) -> None:
        where = "GraphSequence"
        indices = np.asarray(self.indices)
        if indices.ndim != 1 or (indices.size and indices.dtype.kind not in "iu"):
            raise NodalError(
                f"{where}: indices must be a 1-D array of integers, got "
                f"{describe_value(self.indices)}"
            )
        try:
            eigenvalues = np.asarray(self.eigenvalues, dtype=np.float64)
            graphs = tuple(self.graphs)
        except (TypeError, ValueError) as exc:
            raise NodalError(
                f"{where}: eigenvalues must be numbers and graphs a sequence of graphs ({exc})"
            ) from None
        if eigenvalues.shape != indices.shape or len(graphs) != indices.size:
            raise NodalError(
                f"{where}: indices, eigenvalues and graphs must have one entry per eigenfunction, "
                f"got {indices.size}, {eigenvalues.size} and {len(graphs)}"
            )
        for n, graph in enumerate(graphs):
            if not isinstance(graph, nx.Graph) or graph.is_directed() or graph.is_multigraph():
                raise NodalError(
                    f"{where}: graphs[{n}] must be an undirected networkx.Graph, got "
                    f"{type(graph).__name__}"
                )
        if not isinstance(self.operator_kind, str):
            raise NodalError(
                f"{where}: operator_kind must be a str, got {type(self.operator_kind).__name__}"
            )
        if indices.size and (indices.min() < 1 or indices.max() > np.iinfo(np.int64).max):
            bad = indices[(indices < 1) | (indices > np.iinfo(np.int64).max)]
            raise NodalError(
                f"{where}: indices must be 1-based eigenfunction indices (>= 1, as in "
                f"nodal_domains), got {int(bad[0])}"
            )
        if not np.isfinite(eigenvalues).all():
            raise NodalError(f"{where}: eigenvalues must be finite, got {eigenvalues.tolist()}")
        values, counts = np.unique(indices, return_counts=True)
        if (counts > 1).any():
            raise NodalError(
                f"{where}: indices must not repeat, got {values[counts > 1].tolist()} more "
                "than once"
            )
        object.__setattr__(self, "indices", _read_only(indices.astype(np.int64)))
        object.__setattr__(self, "eigenvalues", _read_only(eigenvalues))
        area = self.area
        if isinstance(area, (bool, np.bool_)) or not isinstance(area, (int, float, np.number)):
            raise NodalError(f"{where}: area must be a number, got {describe_value(area)}")
        if not 0 < float(area) < math.inf:
            raise NodalError(f"{where}: area must be finite and > 0, got {float(area)!r}")
        if self.operator_kind not in operator_kinds():
            raise NodalError(
                f"{where}: operator_kind must be one of {', '.join(operator_kinds())}, got "
                f"{self.operator_kind!r}"
            )
        # A graph that is not frozen yet is copied first: freezing it would change the caller's.
        frozen = tuple(g if nx.is_frozen(g) else nx.freeze(g.copy()) for g in graphs)
        object.__setattr__(self, "graphs", frozen)
        object.__setattr__(self, "area", float(area))

    def __len__(self) -> int:
        return len(self.graphs)

    def __iter__(self) -> Iterator[nx.Graph]:
        return iter(self.graphs)

    def graph(self, index: int) -> nx.Graph:
        """``G_i`` of the eigenfunction of 1-based index `index`.

        Raises
        ------
        NodalError
            `index` is not one of `indices`.
        """
        where = np.flatnonzero(self.indices == index) if _is_integer(index) else []
        if len(where) == 0:
            raise NodalError(
                f"GraphSequence.graph: index must be one of the sequence's indices "
                f"{_span(self.indices)}, got {describe_value(index)}"
            )
        return self.graphs[int(where[0])]

    @property
    def n_domains(self) -> np.ndarray:
        """Number of nodes (nodal domains) of each graph, read-only int64."""
        return _read_only(np.array([g.number_of_nodes() for g in self.graphs], dtype=np.int64))

    @property
    def n_edges(self) -> np.ndarray:
        """Number of edges (adjacent pairs of domains) of each graph, read-only int64."""
        return _read_only(np.array([g.number_of_edges() for g in self.graphs], dtype=np.int64))

    @property
    def n_positive(self) -> np.ndarray:
        """Number of positive domains of each graph, read-only int64."""
        return _read_only(np.array([_count_sign(g, 1) for g in self.graphs], dtype=np.int64))

    @property
    def n_negative(self) -> np.ndarray:
        """Number of negative domains of each graph, read-only int64."""
        return _read_only(np.array([_count_sign(g, -1) for g in self.graphs], dtype=np.int64))

    def union(self) -> nx.Graph:
        """The descriptor ``G = G_2 u ... u G_n`` of Reuter et al. 2009, Section 5, as one graph.

        Returns
        -------
        networkx.Graph
            Frozen; the disjoint union of the graphs: node ``(i, d)`` is domain ``d`` of ``G_i``
            with its attributes and ``index`` (``i``), edges within each ``G_i`` with theirs.
            Graph attributes ``area`` and ``operator_kind``.
        """
        union = nx.Graph(area=self.area, operator_kind=self.operator_kind)
        for i, graph in zip(self.indices.tolist(), self.graphs, strict=True):
            union.add_nodes_from(
                ((i, d), {**data, "index": i}) for d, data in graph.nodes(data=True)
            )
            union.add_edges_from(
                ((i, d), (i, e), dict(data)) for d, e, data in graph.edges(data=True)
            )
        return nx.freeze(union)

    def __repr__(self) -> str:
        return (
            f"GraphSequence(kind={self.operator_kind!r}, indices={_span(self.indices)}, "
            f"n_domains={self.n_domains.tolist()})"
        )

    # -- JSON ------------------------------------------------------------------------------

    def to_json(self, *, indent: int | None = None) -> str:
        """The sequence as JSON text: networkx node-link data of each graph, and the metadata.

        Floats are written by ``repr`` (the shortest text that reads back to the same float), so
        `from_json` gives back the same numbers to the bit. The document is an object with
        ``format`` (``"nodalgraph.GraphSequence"``), ``version`` (2), ``operator_kind``,
        ``area``, ``indices``, ``eigenvalues`` and ``graphs`` (one
        ``networkx.node_link_data(G, edges="edges")`` each).

        Parameters
        ----------
        indent : int, optional
            As in `json.dumps`; None gives the most compact text.

        Returns
        -------
        str
        """
        from . import __version__

        document = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "nodalgraph_version": __version__,
            "operator_kind": self.operator_kind,
            "area": self.area,
            "indices": self.indices.tolist(),
            "eigenvalues": self.eigenvalues.tolist(),
            "graphs": [nx.node_link_data(graph, edges="edges") for graph in self.graphs],
        }
        # allow_nan=False: the document stays standard JSON (every value here is finite).
        try:
            return json.dumps(document, indent=indent, sort_keys=True, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise NodalError(
                f"GraphSequence.to_json: the graphs hold a value JSON cannot write ({exc}); "
                "graphs of ng.graph_sequence hold plain numbers only"
            ) from None

    @classmethod
    def from_json(cls, text) -> GraphSequence:
        """Read a sequence from the JSON text of `to_json`.

        Parameters
        ----------
        text : str or bytes

        Returns
        -------
        GraphSequence

        Raises
        ------
        NodalError
            The text is not JSON, or not a graph sequence of a supported version: the message
            names the first field that is missing or wrong (e.g. ``graphs[2].nodes[0].area``).
        """
        return _from_text(text, "GraphSequence.from_json")

    def write_json(self, path) -> Path:
        """Write `to_json` to a ``.json`` file, whole or not at all (`nodalgraph.output`).

        Returns
        -------
        Path

        Raises
        ------
        RenderError
            A `path` that does not end in ``.json`` or cannot be written.
        """
        where = "GraphSequence.write_json"
        path = output_path(path, [".json"], where)
        text = self.to_json()
        with written_atomically(path, where) as partial:
            partial.write_text(text, encoding="utf-8")
        return path

    @classmethod
    def read_json(cls, path) -> GraphSequence:
        """Read a sequence from a file written by `write_json`.

        Raises
        ------
        NodalError
            The file cannot be read, or its contents are not a graph sequence (see `from_json`).
        """
        where = "GraphSequence.read_json"
        if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
            raise NodalError(
                f"{where}: path must be a str or os.PathLike, got {describe_value(path)}"
            )
        try:
            text = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise NodalError(f"{where}: cannot read {os.fspath(path)!r} ({exc})") from None
        return _from_text(text, f"{where}: {os.fspath(path)!r}")


def graph_sequence(spectrum: Spectrum, indices=None) -> GraphSequence:
    """The decomposition graphs ``G_i`` of the eigenfunctions of a spectrum (Section 5).

    Parameters
    ----------
    spectrum : Spectrum
    indices : sequence of int, optional
        1-based eigenfunction indices (as in `nodalgraph.nodal_domains`), in the order wanted,
        without repeats. Default: every non-constant eigenfunction, ``c + 1..k``, with ``c`` the
        number of mesh components without a Dirichlet boundary condition: the locally constant
        functions, ``lambda = 0`` with multiplicity ``c``, come first in the spectrum. That is
        ``2..k`` on a connected closed surface or under Neumann conditions, ``1..k`` under
        Dirichlet conditions on a connected open surface, ``3..k`` on two closed components.
        The count is topological, not a threshold on the eigenvalues: no threshold separates
        the rounding of a computed zero eigenvalue (a few eps times the operator's norm) from a
        genuine ``lambda_2`` on every mesh (``lambda_2`` over that norm falls like 1/n with the
        vertex count n, and further on thin necks), and an operator that is not exactly zero on
        constants (``levy``, whose lowest eigenvalue is negative) still has its near-constant
        modes first.

    Returns
    -------
    GraphSequence
        One `decomposition_graph` a index.

    Raises
    ------
    NodalError
        `spectrum` not a Spectrum, `indices` not integers in ``1..k`` or repeated or empty, or a
        spectrum of constants alone under the default indices (solve for more eigenpairs).

    Notes
    -----
    On a mesh of several components, an eigenfunction of one component is zero on the others
    in exact arithmetic (unless they share its eigenvalue), and rounding there, whose random
    signs would make dozens of spurious domains. `nodalgraph.nodal_domains` takes an
    eigenfunction's values at most ``nodal.EIGENVECTOR_ZERO`` of its largest magnitude as exact
    zeros, so such a component holds no domain (its area counts in the graph's ``nodal_area``).
    An eigenfunction shared by several components (an eigenspace mixing them) keeps its domains
    on each. An operator that couples components (``belkin``, whose heat-kernel neighbourhoods
    reach across gaps narrower than its cut-off) has small genuine values on the others: those
    at most that fraction of the peak are zeros as well, larger ones keep their domains.
    """
    where = "graph_sequence"
    domains = _domains(where, spectrum, indices)
    graphs = tuple(
        _graph(decomposition, i, float(spectrum.eigenvalues[i - 1]))
        for i, decomposition in domains.items()
    )
    chosen = np.array(list(domains), dtype=np.int64)
    return GraphSequence(
        indices=chosen,
        eigenvalues=spectrum.eigenvalues[chosen - 1],
        graphs=graphs,
        area=float(spectrum.operator.mesh.area),
        operator_kind=spectrum.operator.kind,
    )


def default_indices(spectrum: Spectrum) -> np.ndarray:
    """The eigenfunction indices `graph_sequence` takes by default: every non-constant one.

    Parameters
    ----------
    spectrum : Spectrum

    Returns
    -------
    ndarray of int64
        ``c + 1..k``, ``c`` the number of mesh components without a Dirichlet boundary
        condition (see `graph_sequence`); read-only.

    Raises
    ------
    NodalError
        `spectrum` not a Spectrum, or one that holds the constants alone.
    """
    where = "default_indices"
    _check_spectrum(where, spectrum)
    return _read_only(_default(where, spectrum))


def eigenfunction_domains(spectrum: Spectrum, indices=None) -> dict:
    """The nodal domains `graph_sequence` builds its graphs from, by eigenfunction index.

    `nodalgraph.nodal_domains` of each eigenfunction, except on meshes of several components,
    where an eigenfunction is first set to 0 on the components where it is numerically zero
    (see `graph_sequence`); such a decomposition is of a function given by values (its
    ``index`` is None).

    Parameters
    ----------
    spectrum : Spectrum
    indices : sequence of int, optional
        As in `graph_sequence`.

    Returns
    -------
    dict of int to NodalDecomposition
        In the order of `indices`; node ``d`` of ``G_i`` is domain ``d`` of entry ``i``.

    Raises
    ------
    NodalError
        As `graph_sequence`.
    """
    return _domains("eigenfunction_domains", spectrum, indices)


def _check_spectrum(where: str, spectrum) -> None:
    if not isinstance(spectrum, Spectrum):
        raise NodalError(
            f"{where}: spectrum must be a Spectrum (ng.eigensolve), got {type(spectrum).__name__}"
        )


def _default(where: str, spectrum: Spectrum) -> np.ndarray:
    first = _n_constants(spectrum.operator) + 1
    if first > spectrum.k:
        raise NodalError(
            f"{where}: the spectrum holds k={spectrum.k} eigenpairs, all of them the constants "
            f"of the mesh's {first - 1} components; solve for more (k > {first - 1}) or give "
            "indices"
        )
    return np.arange(first, spectrum.k + 1, dtype=np.int64)


def _domains(where: str, spectrum, indices) -> dict:
    _check_spectrum(where, spectrum)
    if indices is None:
        chosen = _default(where, spectrum)
    else:
        chosen = _checked_indices(where, spectrum, indices)
    return {i: nodal_domains(spectrum, i) for i in chosen.tolist()}


def _n_constants(operator) -> int:
    """The number of mesh components on which the constants are admissible functions."""
    mesh = operator.mesh
    if operator.boundary != "dirichlet":
        return mesh.n_components
    fixed = np.unique(mesh.vertex_components[mesh.boundary_vertices]).size
    return mesh.n_components - fixed


def _checked_indices(where: str, spectrum: Spectrum, indices) -> np.ndarray:
    if isinstance(indices, (str, bytes)) or not isinstance(indices, (Sequence, range, np.ndarray)):
        raise NodalError(
            f"{where}: indices must be a sequence of 1-based eigenfunction indices in "
            f"1..{spectrum.k}, got {describe_value(indices)}"
        )
    items = list(np.asarray(indices).ravel()) if isinstance(indices, np.ndarray) else indices
    if not items:
        raise NodalError(f"{where}: indices is empty; give at least one eigenfunction index")
    for item in items:
        if not _is_integer(item):
            raise NodalError(
                f"{where}: indices must be integers (1-based eigenfunction indices), got "
                f"{describe_value(item)} in indices"
            )
        if not 1 <= item <= spectrum.k:
            raise NodalError(
                f"{where}: indices must lie in 1..{spectrum.k} (the spectrum holds k="
                f"{spectrum.k} eigenpairs; index 1 is the first eigenvector), got {int(item)}"
            )
    chosen = np.array([int(item) for item in items], dtype=np.int64)
    values, counts = np.unique(chosen, return_counts=True)
    if (counts > 1).any():
        raise NodalError(
            f"{where}: indices must not repeat, got {values[counts > 1].tolist()} more than once"
        )
    return chosen


def _is_integer(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _count_sign(graph: nx.Graph, sign: int) -> int:
    return sum(1 for _, s in graph.nodes(data="sign") if s == sign)


def _span(indices: np.ndarray) -> str:
    if indices.size and np.array_equal(indices, np.arange(indices[0], indices[0] + indices.size)):
        return f"{int(indices[0])}..{int(indices[-1])}"
    return str(indices.tolist())


# ---------------------------------------------------------------------------------------------
# Reading the JSON form: every field checked, the first defect named by its path.


class _Invalid(Exception):
    """A defect of a JSON document, at a path such as ``graphs[2].nodes[0].area``."""


def _from_text(text, where: str) -> GraphSequence:
    if isinstance(text, (bytes, bytearray)):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise NodalError(f"{where}: the text is not UTF-8 ({exc})") from None
    if not isinstance(text, str):
        raise NodalError(f"{where}: text must be a str (JSON), got {type(text).__name__}")
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise NodalError(
            f"{where}: not JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}"
        ) from None
    except RecursionError:
        # The json module recurses once per nesting level; a graph sequence nests 5 deep.
        raise NodalError(f"{where}: not a graph sequence: the JSON text nests too deeply") from None
    except ValueError as exc:  # an integer of more digits than Python converts (4300)
        raise NodalError(f"{where}: not JSON this reader can hold: {exc}") from None
    try:
        return _from_document(document)
    except _Invalid as exc:
        raise NodalError(f"{where}: not a valid graph sequence: {exc}") from None


def _field(mapping: dict, key: str, path: str):
    if key not in mapping:
        raise _Invalid(f"{path}{key} is missing")
    return mapping[key]


def _object(value, path: str) -> dict:
    if not isinstance(value, dict):
        raise _Invalid(f"{path or 'the document'} must be a JSON object, got {_kind(value)}")
    return value


def _list(value, path: str) -> list:
    if not isinstance(value, list):
        raise _Invalid(f"{path} must be a JSON array, got {_kind(value)}")
    return value


_INT64 = np.iinfo(np.int64)


def _int(value, path: str, low: int = _INT64.min) -> int:
    if not _is_integer(value) or not low <= value <= _INT64.max:
        bounds = f" >= {low}" if low > _INT64.min else " of 64 bits"
        raise _Invalid(f"{path} must be an integer{bounds}, got {_kind(value)}")
    return value


def _float(value, path: str, low: float = -math.inf, strict: bool = False) -> float:
    """`value` as a finite float; at least `low` (above it when `strict`)."""
    number = None
    if not isinstance(value, bool) and isinstance(value, (int, float)):
        try:
            number = float(value)
        except OverflowError:  # an integer beyond float's range
            number = None
    if number is None or not math.isfinite(number):
        raise _Invalid(f"{path} must be a finite number, got {_kind(value)}")
    if number < low or (strict and number == low):
        raise _Invalid(f"{path} must be {'>' if strict else '>='} {low:g}, got {_kind(value)}")
    return number


def _nonnegative(value, path: str):
    return _float(value, path, low=0.0)


def _positive(value, path: str):
    return _float(value, path, low=0.0, strict=True)


def _count(value, path: str):
    return _int(value, path, low=0)


def _point(value, path: str) -> tuple:
    if not isinstance(value, list) or len(value) != 3:
        raise _Invalid(f"{path} must be an array of 3 numbers, got {_kind(value)}")
    return tuple(_float(x, f"{path}[{j}]") for j, x in enumerate(value))


def _kind(value) -> str:
    try:
        text = json.dumps(value)
    except ValueError:  # an integer of more digits than Python converts
        return f"a JSON {type(value).__name__}"
    return text if len(text) <= 40 else f"a JSON {type(value).__name__}"


_CONVERT = {"int": _int, "float": _float, "point": _point}

#: The ranges of the node attributes a valid decomposition gives (beyond their JSON form).
_NODE_RANGES = {
    "area": _positive,
    "area_fraction": _positive,
    "boundary_length": _nonnegative,
    "nodal_boundary_length": _nonnegative,
    "n_boundary_loops": _count,
    "extreme_dof": _count,
}


def _from_document(document) -> GraphSequence:
    document = _object(document, "")
    if document.get("format") != FORMAT:
        raise _Invalid(f"format must be {FORMAT!r}, got {_kind(document.get('format'))}")
    version = _field(document, "version", "")
    if not _is_integer(version) or version not in (1, FORMAT_VERSION):
        raise _Invalid(
            f"version {_kind(version)} is not supported (this nodalgraph reads versions 1 "
            f"and {FORMAT_VERSION})"
        )
    kind = _field(document, "operator_kind", "")
    if not isinstance(kind, str) or kind not in operator_kinds():
        raise _Invalid(
            f"operator_kind must be one of {', '.join(operator_kinds())}, got {_kind(kind)}"
        )
    area = _positive(_field(document, "area", ""), "area")
    indices = [
        _int(i, f"indices[{n}]", low=1)
        for n, i in enumerate(_list(_field(document, "indices", ""), "indices"))
    ]
    eigenvalues = [
        _float(x, f"eigenvalues[{n}]")
        for n, x in enumerate(_list(_field(document, "eigenvalues", ""), "eigenvalues"))
    ]
    items = _list(_field(document, "graphs", ""), "graphs")
    if not len(indices) == len(eigenvalues) == len(items):
        raise _Invalid(
            f"indices, eigenvalues and graphs must have one entry per eigenfunction, got "
            f"{len(indices)}, {len(eigenvalues)} and {len(items)}"
        )
    graphs = tuple(
        _graph_from_data(item, f"graphs[{n}]", indices[n], eigenvalues[n], area, version)
        for n, item in enumerate(items)
    )
    return GraphSequence(
        indices=np.array(indices, dtype=np.int64),
        eigenvalues=np.array(eigenvalues, dtype=np.float64),
        graphs=graphs,
        area=area,
        operator_kind=kind,
    )


def _graph_from_data(
    data, path: str, index: int, eigenvalue: float, area: float, version: int
) -> nx.Graph:
    data = _object(data, path)
    if data.get("directed") is not False or data.get("multigraph") is not False:
        raise _Invalid(f"{path} must be node-link data of an undirected simple graph")
    attributes = _object(_field(data, "graph", f"{path}."), f"{path}.graph")
    where = f"{path}.graph."
    if _int(_field(attributes, "index", where), f"{where}index") != index:
        raise _Invalid(f"{where}index is {attributes['index']}, but indices gives {index}")
    stored = _field(attributes, "eigenvalue", where)
    if _float(stored, f"{where}eigenvalue") != eigenvalue:
        raise _Invalid(f"{where}eigenvalue is {stored!r}, but eigenvalues gives {eigenvalue!r}")
    nodes = _list(_field(data, "nodes", f"{path}."), f"{path}.nodes")
    n = len(nodes)
    contacts = []
    for j, pair in enumerate(
        _list(_field(attributes, "point_contacts", where), f"{where}point_contacts")
    ):
        if not isinstance(pair, list) or len(pair) != 2:
            raise _Invalid(f"{where}point_contacts[{j}] must be a pair of nodes, got {_kind(pair)}")
        contact = tuple(_node(x, f"{where}point_contacts[{j}]", n) for x in pair)
        if not contact[0] < contact[1] or (contacts and contact <= contacts[-1]):
            raise _Invalid(
                f"{where}point_contacts[{j}] must be a pair (d, e) with d < e, the pairs "
                f"sorted and distinct, got {_kind(pair)}"
            )
        contacts.append(contact)
    same_sign = []
    # Version 1 had no same_sign_contacts: its same-sign edges are moved there below.
    for j, triple in enumerate(
        []
        if version == 1
        else _list(_field(attributes, "same_sign_contacts", where), f"{where}same_sign_contacts")
    ):
        at = f"{where}same_sign_contacts[{j}]"
        if not isinstance(triple, list) or len(triple) != 3:
            raise _Invalid(f"{at} must be a triple [d, e, length], got {_kind(triple)}")
        pair = tuple(_node(x, at, n) for x in triple[:2])
        if not pair[0] < pair[1] or (same_sign and pair <= same_sign[-1][:2]):
            raise _Invalid(
                f"{at} must be a triple [d, e, length] with d < e, the pairs sorted and "
                f"distinct, got {_kind(triple)}"
            )
        same_sign.append((*pair, _positive(triple[2], f"{at}[2]")))
    stored_area = _positive(_field(attributes, "area", where), f"{where}area")
    if stored_area != area:
        raise _Invalid(f"{where}area is {stored_area!r}, but the document's area is {area!r}")
    graph = nx.Graph(
        index=index,
        eigenvalue=eigenvalue,
        area=area,
        nodal_length=_nonnegative(
            _field(attributes, "nodal_length", where), f"{where}nodal_length"
        ),
        nodal_area=_nonnegative(_field(attributes, "nodal_area", where), f"{where}nodal_area"),
        point_contacts=contacts,
        same_sign_contacts=same_sign,
    )
    known = set(_GRAPH_ATTRIBUTES) - ({"same_sign_contacts"} if version == 1 else set())
    extra = set(attributes) - known
    if extra:
        # Version 1 kept same-sign pairs as edges: a document of version 1 that also has
        # same_sign_contacts is neither version (its list would be ignored).
        hint = " (version 1 has none: a document with same_sign_contacts is version 2)"
        raise _Invalid(
            f"{where[:-1]} has unknown attributes {sorted(extra)}"
            + (hint if "same_sign_contacts" in extra else "")
        )
    for j, node in enumerate(nodes):
        node = _object(node, f"{path}.nodes[{j}]")
        where = f"{path}.nodes[{j}]."
        if _int(_field(node, "id", where), f"{where}id") != j:
            raise _Invalid(f"{where}id must be {j} (domains are numbered 0..{n - 1} in order)")
        extra = set(node) - set(_NODE_ATTRIBUTES) - {"id"}
        if extra:
            raise _Invalid(f"{where[:-1]} has unknown attributes {sorted(extra)}")
        values = {
            name: _NODE_RANGES.get(name, _CONVERT[form])(
                _field(node, name, where), f"{where}{name}"
            )
            for name, (_, form) in _NODE_ATTRIBUTES.items()
        }
        if values["sign"] not in (-1, 1):
            raise _Invalid(f"{where}sign must be 1 or -1, got {values['sign']}")
        if not values["extreme_value"] * values["sign"] > 0:
            raise _Invalid(
                f"{where}extreme_value {values['extreme_value']!r} does not have the domain's "
                f"sign {values['sign']}"
            )
        # area_fraction is area / the surface area, computed so when written (a few ulps here).
        fraction = values["area"] / area
        if abs(values["area_fraction"] - fraction) > 4 * np.finfo(float).eps * fraction:
            raise _Invalid(
                f"{where}area_fraction is {values['area_fraction']!r}, but area / the surface "
                f"area is {fraction!r}"
            )
        graph.add_node(j, **values)
    # The domains and the zero set partition the surface (`decomposition_graph`): to rounding.
    covered = sum(graph.nodes[d]["area"] for d in graph) + graph.graph["nodal_area"]
    if not abs(covered - area) <= AREA_TOLERANCE * area:
        raise _Invalid(
            f"{path}: the node areas and nodal_area sum to {covered!r}, but the surface area "
            f"is {area!r} (they partition the surface)"
        )
    for j, edge in enumerate(_list(_field(data, "edges", f"{path}."), f"{path}.edges")):
        edge = _object(edge, f"{path}.edges[{j}]")
        where = f"{path}.edges[{j}]."
        ends = [_node(_field(edge, key, where), f"{where}{key}", n) for key in ("source", "target")]
        if ends[0] == ends[1] or graph.has_edge(*ends):
            raise _Invalid(f"{where[:-1]} repeats an edge or is a loop: {ends}")
        extra = set(edge) - {"source", "target", "length"}
        if extra:
            raise _Invalid(f"{where[:-1]} has unknown attributes {sorted(extra)}")
        graph.add_edge(*ends, length=_positive(_field(edge, "length", where), f"{where}length"))
    if version == 1:
        for d, e, length in sorted(graph.edges(data="length")):
            d, e = min(d, e), max(d, e)
            if graph.nodes[d]["sign"] == graph.nodes[e]["sign"]:
                graph.remove_edge(d, e)
                same_sign.append((d, e, length))
        same_sign.sort()
    for d, e, _ in same_sign:
        if graph.has_edge(d, e) or graph.nodes[d]["sign"] != graph.nodes[e]["sign"]:
            raise _Invalid(
                f"{path}.graph.same_sign_contacts holds {[d, e]}, which is an edge or joins "
                "domains of opposite signs"
            )
    same = [(d, e) for d, e in graph.edges if graph.nodes[d]["sign"] == graph.nodes[e]["sign"]]
    if same:
        raise _Invalid(
            f"{path}.edges joins {list(same[0])}, domains of the same sign (adjacent domains "
            "have opposite signs; same-sign contacts belong in same_sign_contacts)"
        )
    touching = [pair for pair in contacts if graph.has_edge(*pair)]
    if touching:
        raise _Invalid(
            f"{path}.graph.point_contacts holds {list(touching[0])}, which is also an edge "
            "(domains that touch only at points are not adjacent)"
        )
    sharing = sorted(set(contacts) & {(d, e) for d, e, _ in same_sign})
    if sharing:
        raise _Invalid(
            f"{path}.graph.point_contacts holds {list(sharing[0])}, which is also a same-sign "
            "contact (domains that touch only at points share no zero line)"
        )
    # Each segment of the nodal set adds its length to one pair at most.
    paired = math.fsum(length for _, _, length in graph.edges(data="length"))
    paired += math.fsum(length for _, _, length in same_sign)
    nodal_length = graph.graph["nodal_length"]
    if paired > nodal_length * (1 + AREA_TOLERANCE):
        raise _Invalid(
            f"{path}: the lengths of the edges and same_sign_contacts sum to {paired!r}, more "
            f"than nodal_length {nodal_length!r} (each nodal segment joins one pair at most)"
        )
    return nx.freeze(graph)


def _node(value, path: str, n: int) -> int:
    if not _is_integer(value) or not 0 <= value < n:
        raise _Invalid(f"{path} must be a node id in 0..{n - 1}, got {_kind(value)}")
    return value
