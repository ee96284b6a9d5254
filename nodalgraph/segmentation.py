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
from .nodal import NodalDecomposition, NodalError, nodal_domains

__all__ = [
    "CutMesh",
    "Segmentation",
    "as_segmentation",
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
        labels.setflags(write=False)
        object.__setattr__(self, "face_labels", labels)
        if self.signs is not None:
            signs = np.ma.getdata(self.signs) if np.ma.isMaskedArray(self.signs) else self.signs
            signs = np.asarray(signs)
            n_segments = int(labels.max()) + 1 if labels.size else 0
            if (
                signs.ndim != 1
                or signs.dtype.kind not in "biuf"
                or signs.size < n_segments
                or not np.isin(signs, (-1, 0, 1)).all()
            ):
                raise NodalError(
                    f"Segmentation: signs must be -1, 0 or +1, one a segment ({n_segments} "
                    f"segments), got shape {signs.shape}; pass signs=None for unsigned segments"
                )
            signs = signs.astype(np.int8)
            signs.setflags(write=False)
            object.__setattr__(self, "signs", signs)
        if not isinstance(self.description, str):
            raise NodalError(
                f"Segmentation: description must be a str, got {type(self.description).__name__}"
            )

    @property
    def n_segments(self) -> int:
        return int(self.face_labels.max()) + 1 if self.face_labels.size else 0

    @property
    def segment_areas(self) -> np.ndarray:
        """Total face area of each segment, shape (n_segments,), read-only."""
        keep = self.face_labels >= 0
        areas = np.bincount(
            self.face_labels[keep], weights=self.mesh.face_areas[keep], minlength=self.n_segments
        )
        areas.setflags(write=False)
        return areas

    def __repr__(self) -> str:
        return f"Segmentation({self.description!r}, n_segments={self.n_segments})"


def _check_labels(mesh: Mesh, labels, what: str) -> np.ndarray:
    if np.ma.isMaskedArray(labels):
        masked = np.flatnonzero(np.ma.getmaskarray(labels))
        if masked.size:
            raise NodalError(
                f"{what}: face labels are a masked array with {masked.size} masked entries; "
                "give every face a label (-1 for a face in no segment)"
            )
        labels = np.ma.getdata(labels)
    try:
        labels = np.asarray(labels)
    except (TypeError, ValueError):
        raise NodalError(
            f"{what}: face labels must be integers of shape ({mesh.n_faces},), got "
            f"{type(labels).__name__}"
        ) from None
    if labels.shape != (mesh.n_faces,) or not np.issubdtype(labels.dtype, np.integer):
        raise NodalError(
            f"{what}: face labels must be integers of shape ({mesh.n_faces},), got "
            f"{labels.dtype} of shape {labels.shape}"
        )
    if labels.size and labels.min() < -1:
        raise NodalError(f"{what}: face labels must be >= -1, got {labels.min()}")
    if labels.size and labels.max() > np.iinfo(np.int64).max - 1:
        raise NodalError(f"{what}: face labels must fit in int64, got {labels.max()}")
    return labels.astype(np.int64)


def nodal_segmentation(source, index=None, *, values=None) -> Segmentation:
    """The segmentation of the input mesh into the nodal domains of one function.

    Parameters
    ----------
    source : NodalDecomposition, Spectrum, Operator or Mesh
        A decomposition (alone), or what `nodal_domains` accepts.
    index : int, optional
        With a spectrum: the 1-based eigenfunction index, as in `nodal_domains`.
    values : array_like, keyword-only
        With an operator or a mesh: the function's values, as in `nodal_domains`.

    Returns
    -------
    Segmentation
        Faces labelled by the domain covering most of their area, with the domains' signs.

    Raises
    ------
    NodalError
        An `index` or `values` given with a decomposition; otherwise as `nodal_domains`.
    """
    if isinstance(source, NodalDecomposition):
        if index is not None or values is not None:
            raise NodalError(
                "nodal_segmentation: a NodalDecomposition takes neither index nor values (it "
                "already is the decomposition of one function)"
            )
        decomposition = source
    else:
        try:
            decomposition = nodal_domains(source, index, values=values)
        except NodalError as exc:  # the same checks; the message names the function called
            text = str(exc).replace("nodal_domains: ", "nodal_segmentation: ", 1)
            raise NodalError(text) from None
    what = f"eigenfunction {decomposition.index}" if decomposition.index is not None else "function"
    return Segmentation(
        mesh=decomposition.mesh,
        face_labels=decomposition.face_labels,
        signs=decomposition.signs,
        description=f"nodal domains of {what}",
    )


def _face_components(mesh: Mesh, labels: np.ndarray) -> np.ndarray:
    """Split each label into its edge-connected face components; -1 stays -1.

    Components are numbered by their lowest face index.
    """
    pairs = mesh.edge_faces[mesh.edge_face_counts == 2]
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
    picks : sequence of (index, domain) or (index, face), or an integer array of shape (n, 2)
        The 1-based eigenfunction ``index`` (as in `nodal_domains`) and, with ``by="domain"``,
        the 0-based ``domain`` of that eigenfunction, or, with ``by="face"``, a face of the
        input mesh: the pick is then the domain of that eigenfunction that covers it. Segment j
        is pick j; later picks are painted over earlier ones where they overlap. No picks leave
        the whole mesh to `rest`.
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
        `spectrum` not a Spectrum, `picks` not a sequence of pairs, a bad pick (an index that is
        not an integer in 1..k, a domain or face that is not an integer in range, a face in the
        nodal set), an unknown `by` or `rest`.
    """
    where = "compose_segmentation"
    if not isinstance(spectrum, Spectrum):
        raise NodalError(f"{where}: spectrum must be a Spectrum, got {type(spectrum).__name__}")
    if not isinstance(by, str) or by not in ("domain", "face"):
        raise NodalError(f"{where}: by must be 'domain' or 'face', got {by!r}")
    if not isinstance(rest, str) or rest not in ("components", "single", "none"):
        raise NodalError(f"{where}: rest must be 'components', 'single' or 'none', got {rest!r}")
    if isinstance(picks, np.ndarray) and picks.ndim == 2 and picks.shape[1] == 2:
        picks = list(map(tuple, picks))
    if isinstance(picks, (str, bytes)) or not isinstance(picks, Sequence):
        shown = repr(picks) if len(repr(picks)) <= 60 else type(picks).__name__
        raise NodalError(
            f"{where}: picks must be a sequence of pairs (index, {by}), e.g. [(8, 0), (5, 2)], "
            f"got {shown}"
        )
    mesh = spectrum.operator.mesh
    labels = np.full(mesh.n_faces, -1, dtype=np.int64)
    signs = []
    resolved = []
    decompositions: dict[int, NodalDecomposition] = {}
    for j, pick in enumerate(picks):
        if isinstance(pick, (str, bytes)):
            pick = None  # a two-letter string would unpack into a pair
        try:
            index, target = pick
        except (TypeError, ValueError):
            raise NodalError(
                f"{where}: pick {j} must be a pair (index, {by}), got {pick!r}"
            ) from None
        index = _pick_index(spectrum, index, j)
        if index not in decompositions:
            decompositions[index] = nodal_domains(spectrum, index)
        decomposition = decompositions[index]
        domain = _picked_domain(decomposition, target, by, j)
        labels[decomposition.face_labels == domain] = j
        signs.append(int(decomposition.signs[domain]))
        resolved.append((index, int(target)))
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
    text = ", ".join(f"{i}:{k}" for i, k in resolved)
    return Segmentation(mesh, face_labels, segment_signs, f"composed from ({text}) by {by}")


def _is_integer(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _pick_index(spectrum: Spectrum, index, j: int) -> int:
    if not _is_integer(index):
        raise NodalError(
            f"compose_segmentation: pick {j}: the index must be an integer, the 1-based "
            f"eigenfunction index, got {index!r}"
        )
    if not 1 <= index <= spectrum.k:
        raise NodalError(
            f"compose_segmentation: pick {j}: index={int(index)} is outside 1..{spectrum.k} "
            f"(eigenfunction indices count from 1; the spectrum holds k={spectrum.k})"
        )
    return int(index)


def _picked_domain(decomposition: NodalDecomposition, target, by: str, j: int) -> int:
    if not _is_integer(target):
        raise NodalError(
            f"compose_segmentation: pick {j}: the {by} must be an integer, got {target!r}"
        )
    if by == "face":
        if not 0 <= target < decomposition.mesh.n_faces:
            raise NodalError(
                f"compose_segmentation: pick {j}: face {target} is outside "
                f"0..{decomposition.mesh.n_faces - 1}"
            )
        domain = int(decomposition.face_labels[target])
        if domain < 0:
            raise NodalError(
                f"compose_segmentation: pick {j}: face {target} lies in the nodal set of "
                f"eigenfunction {decomposition.index}; pick a face inside a domain"
            )
        return domain
    if not 0 <= target < decomposition.n_domains:
        raise NodalError(
            f"compose_segmentation: pick {j}: domain {target} is outside "
            f"0..{decomposition.n_domains - 1} (eigenfunction {decomposition.index} has "
            f"{decomposition.n_domains} domains)"
        )
    return int(target)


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
            "overlay_segmentations: segmentations must be a list of Segmentation, "
            f"NodalDecomposition or CutMesh values, got {type(segmentations).__name__}"
        )
    if not isinstance(connected, (bool, np.bool_)):
        raise NodalError(
            f"overlay_segmentations: connected must be True or False, got {connected!r}"
        )
    items = [
        as_segmentation(s) if isinstance(s, (NodalDecomposition, CutMesh)) else s
        for s in segmentations
    ]
    if not items:
        raise NodalError(
            "overlay_segmentations: segmentations is empty; give at least one segmentation"
        )
    for n, item in enumerate(items):
        if not isinstance(item, Segmentation):
            raise NodalError(
                f"overlay_segmentations: segmentations[{n}] is a {type(item).__name__}, not a "
                "Segmentation, NodalDecomposition or CutMesh"
            )
    mesh = items[0].mesh
    for n, item in enumerate(items):
        same = item.mesh is mesh or (
            item.mesh.faces.shape == mesh.faces.shape
            and np.array_equal(item.mesh.faces, mesh.faces)
        )
        if not same:
            raise NodalError(
                f"overlay_segmentations: segmentations[{n}] is on {item.mesh.name} "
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

    Every array is read-only.

    Attributes
    ----------
    mesh : Mesh
        The PL mesh of the decomposition with a vertex added at every edge crossing and every
        split triangle cut along its zero segment (into 2 or 3 triangles); conforming.
    face_labels : ndarray of int64, shape (mesh.n_faces,)
        Domain of each face (the numbering of the decomposition); every face lies in one domain,
        or in the nodal set (-1, triangles with three zero corners).
    parent_face : ndarray of int64, shape (mesh.n_faces,)
        The face of the decomposition's input mesh each face lies in.
    values : ndarray of float64, shape (mesh.n_vertices,)
        The function at the vertices: the input values (0 at snapped vertices), 0 at the new
        vertices.
    signs : ndarray of int8, shape (n_domains,)
        Sign of each domain.
    snapped : ndarray of int64
        Vertices a crossing lay within `SNAP_FRACTION` of its edge from, moved onto them (their
        value is 0 in `values`), sorted.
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
        Its domain areas equal ``decomposition.areas`` to rounding (the split is exact) when no
        crossing was snapped.

    Raises
    ------
    NodalError
        `decomposition` is not a NodalDecomposition.

    Notes
    -----
    The cut is read from the decomposition: each split face (`split_faces`) is replaced by the
    triangle of its lone corner, ``(corner j, p, q)``, and the rest, ``(p, corner j + 1,
    corner j + 2, q)``, split along its shorter diagonal, with ``p, q`` the face's nodal points
    (`split_points`). A crossing at fraction ``t < SNAP_FRACTION`` of an edge from one of its
    ends moves onto that end (whose value becomes 0), so that the cut creates no sliver
    triangle: the parts that collapse are dropped, and a part with a point on a straight side
    is split through that point. Snapping moves area by at most `SNAP_FRACTION` of the faces
    beside the snapped vertex; should a snapped vertex have been the only link between two parts
    of a domain, both parts keep that domain's number (labels refer to the input decomposition).
    """
    if not isinstance(decomposition, NodalDecomposition):
        raise NodalError(
            "cut_along_nodal_lines: decomposition must be a NodalDecomposition, got "
            f"{type(decomposition).__name__}"
        )
    pl = decomposition.pl_mesh
    nodal = decomposition.nodal_set
    n_vertices = pl.n_vertices

    # Where each nodal point goes: a zero vertex stays, a crossing near an end moves onto it,
    # every other crossing becomes a new vertex.
    crossing = np.flatnonzero(nodal.point_edge >= 0)
    t = nodal.point_fractions[crossing]
    ends = pl.edges[nodal.point_edge[crossing]]
    near_first, near_second = t < SNAP_FRACTION, t > 1 - SNAP_FRACTION
    fresh = crossing[~(near_first | near_second)]
    node = nodal.point_vertex.copy()
    node[crossing[near_first]] = ends[near_first, 0]
    node[crossing[near_second]] = ends[near_second, 1]
    node[fresh] = n_vertices + np.arange(fresh.size)
    snapped = np.unique(np.concatenate([ends[near_first, 0], ends[near_second, 1]]))
    values = np.concatenate([decomposition.values, np.zeros(fresh.size)])
    values[snapped] = 0.0
    vertices = np.concatenate([pl.vertices, nodal.points[fresh]])

    split = decomposition.split_faces
    j = decomposition.split_corners
    rows = np.arange(split.size)
    corners = pl.faces[split]
    a, b, c = corners[rows, j], corners[rows, (j + 1) % 3], corners[rows, (j + 2) % 3]
    p = node[decomposition.split_points[:, 0]]
    q = node[decomposition.split_points[:, 1]]
    lone_domain, other_domain = decomposition.split_domains.T
    # The lone part (a, p, q) collapses when p or q is a; the rest (p, b, c, q) loses p when it
    # is b and q when it is c. When p is a, the rest (a, b, c, q) has q inside its side c-a and
    # is split through q (the diagonal a-c would leave a flat triangle); when q is a, through p.
    p_a, q_a, p_b, q_c = p == a, q == a, p == b, q == c
    lone_ok = ~p_a & ~q_a
    quad = ~p_a & ~q_a & ~p_b & ~q_c
    through_q = p_a & ~q_a & ~q_c
    through_p = q_a & ~p_a & ~p_b
    keep_bcq = p_b & ~q_c & ~q_a
    keep_pbc = q_c & ~p_b & ~p_a
    whole = (p_a & (q_a | q_c)) | (q_a & p_b)
    pq, bq, cq, pp = p[quad], b[quad], c[quad], q[quad]
    diagonal_pc = np.linalg.norm(vertices[pq] - vertices[cq], axis=1)
    diagonal_bq = np.linalg.norm(vertices[bq] - vertices[pp], axis=1)
    short = (diagonal_pc <= diagonal_bq)[:, None]
    triangles = [
        (np.stack([a, p, q], 1)[lone_ok], lone_ok, lone_domain),
        (np.where(short, np.stack([pq, bq, cq], 1), np.stack([pq, bq, pp], 1)), quad, None),
        (np.where(short, np.stack([pq, cq, pp], 1), np.stack([bq, cq, pp], 1)), quad, None),
        (np.stack([a, b, q], 1)[through_q], through_q, None),
        (np.stack([b, c, q], 1)[through_q | keep_bcq], through_q | keep_bcq, None),
        (np.stack([p, b, c], 1)[through_p | keep_pbc], through_p | keep_pbc, None),
        (np.stack([p, c, a], 1)[through_p], through_p, None),
        (np.stack([a, b, c], 1)[whole], whole, None),
    ]
    kept = np.ones(pl.n_faces, dtype=bool)
    kept[split] = False
    kept = np.flatnonzero(kept)
    faces = [pl.faces[kept]] + [tri for tri, _, _ in triangles]
    labels = [decomposition.pl_face_labels[kept]] + [
        (domain if domain is not None else other_domain)[which] for _, which, domain in triangles
    ]
    pl_parent = [kept] + [split[which] for _, which, _ in triangles]
    mesh = Mesh(vertices, np.concatenate(faces), name=f"{pl.name} cut along nodal lines")
    face_labels = np.concatenate(labels)
    parent_face = decomposition.parent_face[np.concatenate(pl_parent)]
    for array in (face_labels, parent_face, values, snapped):
        array.setflags(write=False)
    return CutMesh(
        mesh=mesh,
        face_labels=face_labels,
        parent_face=parent_face,
        values=values,
        signs=decomposition.signs,
        snapped=snapped,
    )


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
