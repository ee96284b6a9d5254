"""Segmentations induced by nodal domains (Reuter et al. 2009, Section 4.2).

Each eigenfunction induces a segmentation of the mesh into its nodal domains. This module turns
`NodalDecomposition` values into per-face segmentations of the input mesh, composes domains picked
from several eigenfunctions into one segmentation (the paper's Figure 12), overlays segmentations
(their common refinement), cuts the mesh along the nodal lines so that segment boundaries are the
smooth zero lines, and writes coloured PLY files.

Face labels are integers 0..n_segments-1; -1 marks faces that belong to no segment (faces lying
entirely in the nodal set, or faces a composition leaves out).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .eigen import Spectrum
from .mesh import Mesh
from .nodal import (
    NodalDecomposition,
    NodalError,
    _nodal_pieces,
    _node_positions,
    _topology,
    nodal_domains,
)

__all__ = [
    "CutMesh",
    "as_segmentation",
    "Segmentation",
    "compose_segmentation",
    "cut_along_nodal_lines",
    "nodal_segmentation",
    "overlay_segmentations",
    "segment_colors",
    "write_ply",
]

#: The paper's colours: blue where the eigenfunction is negative, red where it is positive.
NEGATIVE_RGB = (45, 85, 200)
POSITIVE_RGB = (210, 45, 40)
UNLABELLED_RGB = (170, 170, 170)

#: A crossing closer to a vertex than this fraction of its edge is moved onto the vertex when
#: cutting, so that no sliver triangle is created (`Mesh` rejects faces whose area is below 1e-12
#: of the longest edge squared; a cut at fraction t of an edge leaves area ~t of the face).
SNAP_FRACTION = 1e-6


@dataclass(frozen=True, eq=False)
class Segmentation:
    """A per-face segmentation of a mesh.

    Attributes
    ----------
    mesh : Mesh
    face_labels : ndarray of int64, shape (n_faces,)
        Segment of each face, 0..n_segments-1, or -1 for a face in no segment.
    signs : ndarray of int8, shape (n_segments,), or None
        Sign of the eigenfunction on each segment (+1, -1; 0 where a segment has no single
        sign), None when the segmentation has no signs (overlays).
    description : str
        How it was made (e.g. "nodal domains of eigenfunction 5").
    """

    mesh: Mesh
    face_labels: np.ndarray
    signs: np.ndarray | None = None
    description: str = ""

    def __post_init__(self):
        if not isinstance(self.mesh, Mesh):
            raise NodalError(
                f"Segmentation: mesh must be a nodalgraph.Mesh, got {type(self.mesh).__name__}"
            )
        labels = _check_labels(self.mesh, self.face_labels, "Segmentation")
        object.__setattr__(self, "face_labels", labels)
        if self.signs is not None:
            signs = np.asarray(self.signs)
            n_segments = int(labels.max()) + 1 if labels.size else 0
            if signs.ndim != 1 or signs.size < n_segments or not np.isin(signs, (-1, 0, 1)).all():
                raise NodalError(
                    f"Segmentation: signs must be -1, 0 or +1, one a segment ({n_segments} "
                    f"segments), got shape {signs.shape}; pass signs=None for unsigned segments"
                )
            object.__setattr__(self, "signs", signs.astype(np.int8))

    @property
    def n_segments(self) -> int:
        return int(self.face_labels.max()) + 1 if self.face_labels.size else 0

    @property
    def segment_areas(self) -> np.ndarray:
        """Total face area of each segment, shape (n_segments,)."""
        keep = self.face_labels >= 0
        return np.bincount(
            self.face_labels[keep], weights=self.mesh.face_areas[keep], minlength=self.n_segments
        )

    def __repr__(self) -> str:
        return f"Segmentation({self.description!r}, n_segments={self.n_segments})"


def _check_labels(mesh: Mesh, labels, what: str) -> np.ndarray:
    labels = np.asarray(labels)
    if labels.shape != (mesh.n_faces,) or not np.issubdtype(labels.dtype, np.integer):
        raise NodalError(
            f"{what}: face labels must be integers of shape ({mesh.n_faces},), got "
            f"{labels.dtype} of shape {labels.shape}"
        )
    if labels.size and labels.min() < -1:
        raise NodalError(f"{what}: face labels must be >= -1, got {labels.min()}")
    return labels.astype(np.int64)


def nodal_segmentation(source, which=None) -> Segmentation:
    """The segmentation of the input mesh into the nodal domains of one function.

    Parameters
    ----------
    source : NodalDecomposition, Spectrum, Operator or Mesh
        A decomposition, or what `nodal_domains` accepts.
    which : int or array_like, optional
        The eigenfunction index (1-based, as in `nodal_domains`) or the function's values; not
        used with a decomposition.

    Returns
    -------
    Segmentation
        Faces labelled by the domain covering most of their area, with the domains' signs.

    Raises
    ------
    NodalError
        Bad index or values (see `nodal_domains`).
    """
    decomposition = source if isinstance(source, NodalDecomposition) else None
    if decomposition is None:
        decomposition = nodal_domains(source, which)
    what = f"eigenfunction {decomposition.index}" if decomposition.index is not None else "function"
    return Segmentation(
        mesh=decomposition.mesh,
        face_labels=np.asarray(decomposition.face_labels, dtype=np.int64),
        signs=np.asarray(decomposition.signs, dtype=np.int8),
        description=f"nodal domains of {what}",
    )


def _face_components(mesh: Mesh, labels: np.ndarray) -> np.ndarray:
    """Split each label into its edge-connected face components; -1 stays -1.

    Components are numbered by their lowest face index.
    """
    topo = _topology(mesh)
    pairs = topo.edge_faces[(topo.edge_faces >= 0).all(axis=1)]
    joined = (labels[pairs[:, 0]] == labels[pairs[:, 1]]) & (labels[pairs[:, 0]] >= 0)
    a, b = pairs[joined, 0], pairs[joined, 1]
    n = mesh.n_faces
    graph = sp.coo_matrix((np.ones(a.size), (a, b)), shape=(n, n)).tocsr()
    _, components = connected_components(graph, directed=False)
    keep = labels >= 0
    used = np.zeros(components.max() + 1, dtype=bool)
    used[components[keep]] = True
    compact = np.cumsum(used) - 1
    return np.where(keep, compact[components], -1)


def compose_segmentation(
    spectrum: Spectrum,
    picks: Sequence[tuple[int, int]],
    *,
    by: str = "domain",
    rest: str = "components",
) -> Segmentation:
    """Compose domains picked from several eigenfunctions into one segmentation.

    Reuter et al. 2009, Section 4.2 and Figure 12: the head and legs from the 8th eigenfunction,
    the arms from the 5th (or the 12th, with the hands), the rest of the body as one segment.

    Parameters
    ----------
    spectrum : Spectrum
    picks : sequence of (i, k)
        Eigenfunction index ``i`` (1-based, as in `nodal_domains`) and, with ``by="domain"``,
        the domain number ``k`` of that eigenfunction, or, with ``by="face"``, a face ``k`` of
        the input mesh: the pick is then the domain of eigenfunction ``i`` that covers it.
        Segment j is pick j; later picks are painted over earlier ones where they overlap. No
        picks leave the whole mesh to `rest`.
    by : {"domain", "face"}
    rest : {"components", "single", "none"}
        The faces no pick covers: one segment per connected component of them, one segment for
        all of them, or left unlabelled (-1).

    Returns
    -------
    Segmentation
        Segments numbered as the picks (empty ones dropped), then the rest; signs are those of
        the picked domains (0 for the rest).

    Raises
    ------
    NodalError
        Picks that are not a sequence, a bad pick (index outside 1..k, domain or face out of
        range, a face in the nodal set), an unknown `by` or `rest`.
    """
    if not isinstance(spectrum, Spectrum):
        raise NodalError(f"compose_segmentation: spectrum must be a Spectrum, got {type(spectrum)}")
    if by not in ("domain", "face"):
        raise NodalError(f"compose_segmentation: by must be 'domain' or 'face', got {by!r}")
    if rest not in ("components", "single", "none"):
        raise NodalError(
            f"compose_segmentation: rest must be 'components', 'single' or 'none', got {rest!r}"
        )
    if isinstance(picks, (str, bytes)) or not isinstance(picks, Sequence):
        raise NodalError(
            "compose_segmentation: picks must be a sequence of pairs (i, "
            f"{by}), e.g. [(8, 0), (5, 2)], got {picks!r}"
        )
    mesh = spectrum.operator.mesh
    labels = np.full(mesh.n_faces, -1, dtype=np.int64)
    signs = []
    decompositions: dict[int, NodalDecomposition] = {}
    for j, pick in enumerate(picks):
        try:
            i, k = pick
        except (TypeError, ValueError):
            raise NodalError(
                f"compose_segmentation: pick {j} must be a pair (i, {by}), got {pick!r}"
            ) from None
        if i not in decompositions:
            decompositions[i] = nodal_domains(spectrum, i)
        decomposition = decompositions[i]
        domain = _picked_domain(decomposition, k, by, j)
        labels[decomposition.face_labels == domain] = j
        signs.append(int(decomposition.signs[domain]))
    n_picks = len(signs)
    uncovered = labels < 0
    if rest == "single" and uncovered.any():
        labels[uncovered] = n_picks
        signs.append(0)
    elif rest == "components" and uncovered.any():
        parts = _face_components(mesh, np.where(uncovered, 0, -1))
        labels[uncovered] = n_picks + parts[uncovered]
        signs.extend([0] * (int(parts.max()) + 1))
    present, compact = np.unique(labels, return_inverse=True)
    offset = 1 if present[0] == -1 else 0
    face_labels = compact.astype(np.int64) - offset
    segment_signs = np.asarray(signs, dtype=np.int8)[present[offset:]]
    text = ", ".join(f"{i}:{k}" for i, k in picks)
    return Segmentation(mesh, face_labels, segment_signs, f"composed from ({text}) by {by}")


def _picked_domain(decomposition: NodalDecomposition, k, by: str, j: int) -> int:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
        raise NodalError(f"compose_segmentation: pick {j}: the {by} must be an integer, got {k!r}")
    if by == "face":
        if not 0 <= k < decomposition.mesh.n_faces:
            raise NodalError(
                f"compose_segmentation: pick {j}: face {k} is outside "
                f"0..{decomposition.mesh.n_faces - 1}"
            )
        domain = int(decomposition.face_labels[k])
        if domain < 0:
            raise NodalError(
                f"compose_segmentation: pick {j}: face {k} lies in the nodal set of "
                f"eigenfunction {decomposition.index}; pick a face inside a domain"
            )
        return domain
    if not 0 <= k < decomposition.n_domains:
        raise NodalError(
            f"compose_segmentation: pick {j}: eigenfunction {decomposition.index} has "
            f"{decomposition.n_domains} domains (0..{decomposition.n_domains - 1}), got {k}"
        )
    return int(k)


def overlay_segmentations(segmentations: Sequence, *, connected: bool = True) -> Segmentation:
    """The common refinement of several segmentations of one mesh.

    Parameters
    ----------
    segmentations : sequence of Segmentation or NodalDecomposition
        At least one, all on the same mesh (the same `Mesh` object, or equal arrays).
    connected : bool
        Split each cell of the refinement (a combination of labels) into its edge-connected face
        components (True), or keep one segment per combination of labels (False).

    Returns
    -------
    Segmentation
        Two faces share a segment iff they share the segment of every input (and, with
        `connected`, are joined through such faces). A face unlabelled in any input stays -1.
        Segments are numbered by their lowest face.

    Raises
    ------
    NodalError
        No segmentations, items that are not segmentations, segmentations of different meshes,
        or `connected` not a bool.
    """
    if isinstance(segmentations, (str, bytes)) or not isinstance(segmentations, Sequence):
        raise NodalError(
            "overlay_segmentations: segmentations must be a list of Segmentation or "
            f"NodalDecomposition values, got {type(segmentations).__name__}"
        )
    if not isinstance(connected, (bool, np.bool_)):
        raise NodalError(
            f"overlay_segmentations: connected must be True or False, got {connected!r}"
        )
    items = [
        nodal_segmentation(s) if isinstance(s, NodalDecomposition) else s for s in segmentations
    ]
    if not items:
        raise NodalError("overlay_segmentations: give at least one segmentation")
    for n, item in enumerate(items):
        if not isinstance(item, Segmentation):
            raise NodalError(
                f"overlay_segmentations: item {n} is a {type(item).__name__}, not a Segmentation"
            )
    mesh = items[0].mesh
    for n, item in enumerate(items):
        same = item.mesh is mesh or (
            item.mesh.faces.shape == mesh.faces.shape
            and np.array_equal(item.mesh.faces, mesh.faces)
        )
        if not same:
            raise NodalError(
                f"overlay_segmentations: segmentation {n} is on {item.mesh.name} "
                f"({item.mesh.n_faces} faces), not on {mesh.name} ({mesh.n_faces} faces)"
            )
    stacked = np.stack([_check_labels(mesh, s.face_labels, "overlay") for s in items], axis=1)
    unlabelled = (stacked < 0).any(axis=1)
    _, combined = np.unique(stacked, axis=0, return_inverse=True)
    combined = np.where(unlabelled, -1, combined.ravel())
    if connected:
        labels = _face_components(mesh, combined)
    else:
        labels = _first_face_order(combined)
    return Segmentation(mesh, labels, None, f"overlay of {len(items)} segmentations")


def _first_face_order(labels: np.ndarray) -> np.ndarray:
    """Renumber labels >= 0 in the order of their lowest face."""
    keep = labels >= 0
    values, first = np.unique(labels[keep], return_index=True)
    rank = np.empty(values.size, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(values.size)
    out = np.full(labels.shape, -1, dtype=np.int64)
    out[keep] = rank[np.searchsorted(values, labels[keep])]
    return out


# ---------------------------------------------------------------------------------------------
# Cutting along the nodal lines.


@dataclass(frozen=True, eq=False)
class CutMesh:
    """A mesh cut along the nodal lines of a function, with exact domain labels.

    Attributes
    ----------
    mesh : Mesh
        The PL mesh of the decomposition with a vertex added at every edge crossing and every
        crossed triangle split along its zero segment (into 2 or 3 triangles); conforming.
    face_labels : ndarray, shape (mesh.n_faces,)
        Domain of each face (the numbering of the decomposition); every face lies in one domain,
        or in the nodal set (-1, triangles with three zero corners).
    parent_face : ndarray, shape (mesh.n_faces,)
        The face of the decomposition's input mesh each face lies in.
    values : ndarray, shape (mesh.n_vertices,)
        The function at the vertices: the input values (after snapping), 0 at the new vertices.
    signs : ndarray, shape (n_domains,)
        Sign of each domain.
    snapped : ndarray
        Vertices whose value was set to 0 because a crossing lay within `SNAP_FRACTION` of them.
    """

    mesh: Mesh
    face_labels: np.ndarray
    parent_face: np.ndarray
    values: np.ndarray
    signs: np.ndarray
    snapped: np.ndarray

    def segmentation(self) -> Segmentation:
        """The nodal domains as a segmentation of the cut mesh."""
        return Segmentation(self.mesh, self.face_labels, self.signs, "cut along nodal lines")


def cut_along_nodal_lines(decomposition: NodalDecomposition) -> CutMesh:
    """Cut the mesh along the nodal lines, so that segment boundaries are the zero lines.

    Parameters
    ----------
    decomposition : NodalDecomposition

    Returns
    -------
    CutMesh
        Its domain areas equal ``decomposition.areas`` to rounding (the split is exact).

    Raises
    ------
    NodalError
        `decomposition` is not a NodalDecomposition.

    Notes
    -----
    A crossing at fraction ``t < SNAP_FRACTION`` of an edge from one of its ends moves onto that
    end (whose value becomes 0) so that the cut creates no sliver triangle. This can only remove
    vertices from domains; should a snapped vertex have been the only link between two parts of a
    domain, both parts keep that domain's number (labels refer to the input decomposition).
    """
    if not isinstance(decomposition, NodalDecomposition):
        raise NodalError(
            f"cut_along_nodal_lines: expected a NodalDecomposition, got {type(decomposition)}"
        )
    pl = decomposition.pl_mesh
    topo = _topology(pl)
    values = np.array(decomposition.values, dtype=np.float64)
    labels = np.asarray(decomposition.dof_labels)
    e0, e1 = topo.ends
    fu, fv = values[e0], values[e1]
    change = fu * fv < 0
    t = np.zeros(e0.size)
    t[change] = fu[change] / (fu[change] - fv[change])
    near = np.concatenate([e0[change & (t < SNAP_FRACTION)], e1[change & (t > 1 - SNAP_FRACTION)]])
    snapped = np.unique(near)
    values[snapped] = 0.0
    labels = np.where(values != 0, labels, -1)
    signs = np.sign(values).astype(np.int8)
    pieces = _nodal_pieces(topo, values, signs)

    n_vertices = pl.n_vertices
    crossing_edges = np.flatnonzero(values[e0] * values[e1] < 0)
    new_vertex = np.full(e0.size, -1, dtype=np.int64)
    new_vertex[crossing_edges] = n_vertices + np.arange(crossing_edges.size)
    positions = _node_positions(topo, values, n_vertices + crossing_edges)
    vertices = np.concatenate([pl.vertices, positions])

    crossed = pieces.crossed
    lone = pieces.lone
    rows = np.arange(crossed.size)
    corners = topo.faces[crossed]
    k1, k2 = (lone + 1) % 3, (lone + 2) % 3
    a, b, c = corners[rows, lone], corners[rows, k1], corners[rows, k2]
    p_ab = new_vertex[topo.face_edges[crossed, lone]]
    p_ca = new_vertex[topo.face_edges[crossed, k2]]
    zero_b, zero_c = values[b] == 0, values[c] == 0
    lone_label = labels[a]
    other_label = labels[np.where(zero_b, c, b)]
    both = ~zero_b & ~zero_c
    # Two crossings: the lone corner's triangle and the quad beyond, split along its shorter
    # diagonal for better triangles.
    ab, bb, cb, pab, pca = a[both], b[both], c[both], p_ab[both], p_ca[both]
    diag_1 = np.linalg.norm(vertices[pab] - vertices[cb], axis=1)
    diag_2 = np.linalg.norm(vertices[bb] - vertices[pca], axis=1)
    short_1 = (diag_1 <= diag_2)[:, None]
    quad_1 = np.where(short_1, np.stack([pab, bb, cb], 1), np.stack([pab, bb, pca], 1))
    quad_2 = np.where(short_1, np.stack([pab, cb, pca], 1), np.stack([bb, cb, pca], 1))
    new_faces = [
        np.stack([ab, pab, pca], 1),
        quad_1,
        quad_2,
        np.stack([a[zero_b], b[zero_b], p_ca[zero_b]], 1),
        np.stack([b[zero_b], c[zero_b], p_ca[zero_b]], 1),
        np.stack([a[zero_c], p_ab[zero_c], c[zero_c]], 1),
        np.stack([p_ab[zero_c], b[zero_c], c[zero_c]], 1),
    ]
    new_labels = [
        lone_label[both],
        other_label[both],
        other_label[both],
        lone_label[zero_b],
        other_label[zero_b],
        lone_label[zero_c],
        other_label[zero_c],
    ]
    new_parents = [crossed[both]] * 3 + [crossed[zero_b]] * 2 + [crossed[zero_c]] * 2
    keep = np.ones(pl.n_faces, dtype=bool)
    keep[crossed] = False
    kept = np.flatnonzero(keep)
    kept_labels = _plain_face_labels(labels, topo.faces[kept])
    faces = np.concatenate([topo.faces[kept], *new_faces])
    face_labels = np.concatenate([kept_labels, *new_labels])
    pl_parent = np.concatenate([kept, *new_parents])
    mesh = Mesh(vertices, faces, name=f"{pl.name} cut along nodal lines")
    out_values = np.concatenate([values, np.zeros(crossing_edges.size)])
    return CutMesh(
        mesh=mesh,
        face_labels=face_labels,
        parent_face=np.asarray(decomposition.parent_face)[pl_parent],
        values=out_values,
        signs=np.asarray(decomposition.signs),
        snapped=snapped,
    )


def _plain_face_labels(labels: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Label of faces of one sign: the label of any nonzero corner (-1 if all are zero)."""
    return labels[faces].max(axis=1)


# ---------------------------------------------------------------------------------------------
# Colours and PLY output.


def segment_colors(segmentation, colors: str = "domain") -> np.ndarray:
    """RGBA colours (uint8) of every face of a segmentation.

    Parameters
    ----------
    segmentation : Segmentation, NodalDecomposition or CutMesh
    colors : {"domain", "sign"}
        One colour per segment (matplotlib's tab20, cycled), or the paper's blue for negative
        and red for positive segments (Reuter et al. 2009, Figure 7). Unlabelled faces are grey.

    Returns
    -------
    ndarray of uint8, shape (n_faces, 4)

    Raises
    ------
    NodalError
        Unknown `colors`, or "sign" for a segmentation without signs.
    """
    segmentation = as_segmentation(segmentation)
    labels = segmentation.face_labels
    rgba = np.empty((labels.size, 4), dtype=np.uint8)
    rgba[:, 3] = 255
    rgba[:, :3] = UNLABELLED_RGB
    keep = labels >= 0
    if colors == "sign":
        if segmentation.signs is None:
            raise NodalError(
                f"segment_colors: {segmentation.description!r} has no signs; use colors='domain'"
            )
        table = np.array([NEGATIVE_RGB, UNLABELLED_RGB, POSITIVE_RGB], dtype=np.uint8)
        rgba[keep, :3] = table[np.asarray(segmentation.signs)[labels[keep]] + 1]
    elif colors == "domain":
        import matplotlib

        palette = (np.asarray(matplotlib.colormaps["tab20"].colors) * 255).round().astype(np.uint8)
        rgba[keep, :3] = palette[labels[keep] % len(palette)]
    else:
        raise NodalError(f"segment_colors: colors must be 'domain' or 'sign', got {colors!r}")
    return rgba


def as_segmentation(item) -> Segmentation:
    """The per-face `Segmentation` of a segmentation, a decomposition or a cut mesh.

    Parameters
    ----------
    item : Segmentation, NodalDecomposition or CutMesh

    Returns
    -------
    Segmentation
        `item` itself, ``nodal_segmentation(item)`` or ``item.segmentation()``.

    Raises
    ------
    NodalError
        Anything else.
    """
    if isinstance(item, Segmentation):
        return item
    if isinstance(item, NodalDecomposition):
        return nodal_segmentation(item)
    if isinstance(item, CutMesh):
        return item.segmentation()
    raise NodalError(
        f"expected a Segmentation, NodalDecomposition or CutMesh, got {type(item).__name__}"
    )


def write_ply(segmentation, path, *, colors: str = "domain") -> Path:
    """Write the mesh of a segmentation with per-face colours as a PLY file (through trimesh).

    Parameters
    ----------
    segmentation : Segmentation, NodalDecomposition or CutMesh
    path : str or Path
    colors : {"domain", "sign"}
        See `segment_colors`.

    Returns
    -------
    Path

    Raises
    ------
    NodalError
        See `segment_colors`.
    RenderError
        A path that does not end in ``.ply``, is a folder, lies under a file or cannot be
        written (see `nodalgraph.output.output_path`); nothing is written then.
    """
    import trimesh

    from .output import output_path, written_atomically

    segmentation = as_segmentation(segmentation)
    rgba = segment_colors(segmentation, colors)
    path = output_path(path, [".ply"], "write_ply")
    mesh = segmentation.mesh
    out = trimesh.Trimesh(mesh.vertices, mesh.faces, face_colors=rgba, process=False)
    with written_atomically(path, "write_ply") as partial:
        out.export(partial, file_type="ply")
    return path
