"""Headless pictures of meshes, functions, nodal lines and segmentations (matplotlib Agg).

The mesh is projected orthographically onto the screen plane of a view and drawn as one 2-D
`PolyCollection` in painter's order (far faces first). On closed, consistently oriented meshes the
faces turned away from the viewer are culled, so the far side never shows through. Nodal lines are
thin quads inserted in the same painter's order just after the face they cross: a nearer part of
the surface hides them as it hides faces. No display and no GPU are needed; a 50,000-face mesh
renders in a few seconds.

The default view puts the shape upright. Meshes are stored either +y up or +z up (the shared
models mix both), so the view keeps the file's own upright axis: of +y and +z, the one on which
the shape stands, its centre of mass above the hull of the points it rests on (Fu et al. 2008's
static stability; `_stored_up`). The viewer then looks across the shape's narrowest horizontal
spread, so that the silhouette is largest: a figure is seen from the front, a horse from the
side, a plate from above (`_stored_frame`). A shape that stands on neither axis (a mesh rotated
at random, as the synthetic collection's are) is drawn from its principal axes alone: the axis
of largest spread vertical, its thinner tail of area down, seen from its broadest side
(`_principal_axes`; bipeds, cups and tori come out upright in any orientation, but a rotated
quadruped then stands on its end). An explicit ``view=(elevation, azimuth)`` is matplotlib's
``view_init``, with +z up.

The figures are `matplotlib.figure.Figure` objects drawn on the Agg canvas directly, without
pyplot: no backend is switched and no global figure registry is touched. Every file is written
through `nodalgraph.output`: checked before any drawing, written whole or not at all.
"""

from __future__ import annotations

from collections.abc import Sequence
from numbers import Real
from pathlib import Path

import numpy as np

from .errors import RenderError
from .output import output_path, written_atomically

#: Width of the nodal lines, as a fraction of the picture's extent.
LINE_WIDTH = 0.004

#: The default view's turn away from its upright frame, in degrees (elevation above the
#: broadest side, azimuth about the vertical axis): enough to show the shape's depth, small
#: enough that the broad side still faces the viewer.
DEFAULT_TURN = (15.0, -30.0)

#: A skewness below this fraction of the spread cubed is taken as symmetric (the sign of the
#: axis then follows its largest coordinate): it is rounding, not shape.
SYMMETRIC_SKEW = 1e-9

#: A shape touches the ground where its surface comes within this fraction of its size (the
#: largest side of its bounding box) of its lowest point: scanned and posed models rarely have
#: all their feet at one height to the last digit (a standing figure's heels differ by ~1 %).
SUPPORT_BAND = 0.03

#: A shape stored upright whose vertical spread (standard deviation) is below this fraction of
#: its least horizontal one is flat (a plate, a leaf, a lying hand) and is seen from above; a cup
#: or a table, wider than tall but not flat, is seen from the side.
FLAT = 0.25

#: Two standing margins or two spreads within this relative difference are a tie, decided by a
#: fixed rule: far above rounding, so that the choice is the same for any order of the vertices.
TIE = 1e-6


#: Pictures are written at this resolution.
DPI = 100
#: The largest picture side (inches) and image side (pixels) accepted: a typo like size=3000 would
#: otherwise allocate gigabytes in the Agg canvas. 2**15 pixels is below Agg's hard limit of 2**16.
MAX_SIZE = 100.0
MAX_PIXELS = 2**15


def _matplotlib_frame(view):
    """Unit vectors (right, up, towards the viewer) of matplotlib's (elevation, azimuth) view."""
    elev, azim = np.radians(view[0]), np.radians(view[1])
    eye = np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])
    right = np.array([-np.sin(azim), np.cos(azim), 0.0])
    up = np.cross(eye, right)
    return right, up, eye


def _area_moments(mesh):
    """The shape at unit size and its area moments: (points, weights, centre, moments, offsets).

    `points` are the vertices moved and scaled so that the largest side of the bounding box is
    1 (the default view depends on directions and ratios only, and at unit size no cube or
    square below overflows at any scale a `Mesh` accepts); `weights` the face areas as
    fractions of the total; `centre` the area centroid; `moments` the area-weighted second
    moments of the face centroids about it; `offsets` the face centroids minus `centre`.
    """
    lowest = mesh.vertices.min(axis=0)
    points = (mesh.vertices - lowest) / float(np.ptp(mesh.vertices, axis=0).max())
    weights = mesh.face_areas / mesh.face_areas.sum()
    offsets = points[mesh.faces].mean(axis=1)
    centre = weights @ offsets
    offsets -= centre
    return points, weights, centre, (offsets * weights[:, None]).T @ offsets, offsets


def _standing_margin(points, centre, up: int) -> float:
    """How far inside its support the shape stands with file axis `up` (index) vertical.

    The static-stability test of Fu et al. (2008), "Upright orientation of man-made objects",
    ACM TOG 27(3), section 4: resting on the ground, the shape touches it where its surface comes
    within `SUPPORT_BAND` of its lowest point (`points` are at unit size), and it stands when the
    ground projection of its centre of mass (here the area centroid) lies inside the convex hull
    of those contacts. The
    margin is the distance from that projection to the hull's boundary, as a fraction of the
    footprint (the square root of the area of the hull of the whole projected shape); 0 when the
    shape does not stand.
    """
    from scipy.spatial import ConvexHull, QhullError

    ground = [axis for axis in range(3) if axis != up]
    contacts = points[points[:, up] <= SUPPORT_BAND][:, ground]  # the lowest point is at 0
    try:
        support = ConvexHull(contacts)
        footprint = ConvexHull(points[:, ground]).volume  # a 2-D hull's volume is its area
    except QhullError:  # fewer than three contacts, or all on one line: it cannot stand
        return 0.0
    inside = -(support.equations[:, :2] @ centre[ground] + support.equations[:, 2])
    return max(float(inside.min()), 0.0) / np.sqrt(footprint)


def _stored_up(points, centre) -> int | None:
    """The file axis (1: +y, 2: +z) the shape is stored upright along, None if neither.

    Meshes are stored with +y up (OBJ and PLY exporters, the Stanford scans, the Sumner poses) or
    +z up (CAD, Blender, TOSCA, much of the Princeton benchmark). A shape that stands on neither
    (`_standing_margin`) is taken as stored in no upright convention. One that stands on both is
    upright the way with the larger margin times height (the extent along the axis, as a
    fraction of the shape's size): a figure stands on its feet rather than lying on its back,
    which is steadier but low, and a cup on its base rather than on its side, which is about as
    tall but barely steady. Scores within `TIE` of each other go to +y, as in most viewers.
    """
    heights = np.ptp(points, axis=0)  # the largest is 1
    scores = [_standing_margin(points, centre, up) * heights[up] for up in (1, 2)]
    if max(scores) == 0.0:
        return None
    return 2 if scores[1] > scores[0] * (1.0 + TIE) else 1


def _principal_axes(moments, offsets, weights):
    """(right, up) from the principal axes of the surface's area (the rotation-free fallback).

    The axis of largest spread is up, the middle one right (so the smallest one points at the
    viewer and a tall shape shows its broadest side). Each axis is turned so that the
    area-weighted third moment along it is negative: the longer, thinner tail of the area points
    down (a figure's legs, a tree's trunk) and left.
    """
    spreads, axes = np.linalg.eigh(moments)
    up, right = axes[:, 2], axes[:, 1]
    for k, axis in ((2, up), (1, right)):
        skew = weights @ (offsets @ axis) ** 3
        if abs(skew) > SYMMETRIC_SKEW * max(spreads[k], 1e-300) ** 1.5:
            axis *= -np.sign(skew)
        elif axis[np.argmax(np.abs(axis))] < 0:
            axis *= -1.0
    return right, up


def _stored_frame(moments, up: int):
    """(right, up) of a shape stored upright along file axis `up` (1: +y, 2: +z).

    The viewer looks along the axis of least spread among the vertical and the horizontal
    direction of least spread (from the 2 x 2 horizontal moments): a standing shape is seen from
    its broad side (a figure from the front, an animal from the side), a flat one (`FLAT`) from
    above. Of the two horizontal directions the eye takes the side of the file's front (+z for
    +y up, -y for +z up), then +x; a horizontally isotropic shape (spreads within `TIE`) is seen
    from the front.
    """
    vertical = np.eye(3)[up]
    front = np.eye(3)[2] if up == 1 else -np.eye(3)[1]
    ground = [0, 3 - up]
    spreads, axes = np.linalg.eigh(moments[np.ix_(ground, ground)])
    eye = front
    if spreads[1] - spreads[0] > TIE * spreads[1]:
        eye = np.zeros(3)
        eye[ground] = axes[:, 0]
        side = eye @ front if abs(eye @ front) > TIE else eye[0]
        eye *= np.sign(side) or 1.0
    if moments[up, up] < FLAT**2 * spreads[0]:
        eye, vertical = vertical, -front
    return np.cross(vertical, eye), vertical


def _default_frame(mesh):
    """(right, up, towards the viewer) of the default view, turned by `DEFAULT_TURN`.

    The file's own upright axis when it has one (`_stored_up`, `_stored_frame`); otherwise the
    principal axes of the surface (`_principal_axes`), which depend only on the surface and so
    give the same picture for any rotation of the input (up to the symmetries of the shape).
    """
    points, weights, centre, moments, offsets = _area_moments(mesh)
    up_axis = _stored_up(points, centre)
    if up_axis is None:
        right, up = _principal_axes(moments, offsets, weights)
    else:
        right, up = _stored_frame(moments, up_axis)
    eye = np.cross(right, up)
    elevation, azimuth = np.radians(DEFAULT_TURN)
    turned_eye = np.cos(elevation) * (np.cos(azimuth) * eye + np.sin(azimuth) * right)
    turned_eye += np.sin(elevation) * up
    turned_right = np.cos(azimuth) * right - np.sin(azimuth) * eye
    return turned_right, np.cross(turned_eye, turned_right), turned_eye


def _view_frame(mesh, view):
    """The (right, up, towards the viewer) unit vectors of a checked `view` (None: default)."""
    return _default_frame(mesh) if view is None else _matplotlib_frame(view)


def _outward_sign(mesh) -> float | None:
    """+1 or -1 to turn the face normals outwards on a closed oriented mesh, None otherwise."""
    if not mesh.is_closed or mesh.misoriented_edges.shape[0]:
        return None
    # At unit size: the triple products of the file's coordinates overflow from about 1e103 on.
    lowest = mesh.vertices.min(axis=0)
    p = (mesh.vertices[mesh.faces] - lowest) / float(np.ptp(mesh.vertices, axis=0).max())
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0
    return 1.0 if volume >= 0 else -1.0


def _draw(ax, mesh, face_rgba, view, segments=None, segment_faces=None, cull=True):
    """Draw faces (RGBA floats) and optional nodal segments ((k, 2, 3) points) on 2-D axes.

    Returns the map from (n, 3) points to the axes' coordinates, for drawing over the picture:
    the screen plane at unit size (matplotlib's transforms lose a mesh of size 1e-60).
    """
    from matplotlib.collections import PolyCollection

    right, up, eye = _view_frame(mesh, view)
    frame = np.stack([right, up], axis=1)
    corner = (mesh.vertices @ frame).min(axis=0)
    extent = float(np.ptp(mesh.vertices @ frame, axis=0).max()) or 1.0

    def to_screen(points):
        return (np.asarray(points) @ frame - corner) / extent

    screen = to_screen(mesh.vertices)
    depth = mesh.vertices @ eye
    face_depth = depth[mesh.faces].mean(axis=1)
    normals = mesh.face_normals
    sign = _outward_sign(mesh) if cull else None
    visible = np.ones(mesh.n_faces, dtype=bool)
    if sign is not None:
        visible = sign * (normals @ eye) > 0
    # Flat shading by the angle to a light above the viewer's right shoulder.
    light = eye + 0.4 * up + 0.3 * right
    light /= np.linalg.norm(light)
    facing = normals @ light
    shade = 0.5 + 0.5 * (np.abs(facing) if sign is None else np.clip(sign * facing, 0, 1))
    colors = np.array(face_rgba, dtype=float)
    colors[:, :3] *= shade[:, None]
    # Triangles as quads with a repeated corner: one (n, 4, 2) array in painter's order.
    polygons = [screen[mesh.faces[visible]][:, [0, 1, 2, 2]]]
    poly_colors = [colors[visible]]
    depths = [face_depth[visible]]
    if segments is not None and len(segments):
        keep = visible[segment_faces]
        ends = to_screen(segments[keep])
        along = ends[:, 1] - ends[:, 0]
        norm = np.linalg.norm(along, axis=1, keepdims=True)
        norm[norm == 0] = 1.0
        across = np.stack([-along[:, 1], along[:, 0]], axis=1) / norm * (0.5 * LINE_WIDTH)
        quads = np.stack(
            [ends[:, 0] - across, ends[:, 1] - across, ends[:, 1] + across, ends[:, 0] + across],
            axis=1,
        )
        polygons.append(quads)
        poly_colors.append(np.tile([0.05, 0.05, 0.05, 1.0], (quads.shape[0], 1)))
        # Just in front of the face the segment crosses: drawn after it, before nearer faces.
        depths.append(face_depth[segment_faces[keep]] + 1e-9 * extent)
    all_depths = np.concatenate(depths)
    order = np.argsort(all_depths, kind="stable")
    collection = PolyCollection(
        np.concatenate(polygons)[order],
        facecolors=np.concatenate(poly_colors)[order],
        edgecolors=np.concatenate(poly_colors)[order],
        linewidths=0.15,
    )
    ax.add_collection(collection)
    hi = screen.max(axis=0)
    ax.set_xlim(-0.02, hi[0] + 0.02)
    ax.set_ylim(-0.02, hi[1] + 0.02)
    ax.set_aspect("equal")
    ax.set_axis_off()
    return to_screen


def _function_rgba(mesh, values, cmap, limit):
    import matplotlib

    colormap = matplotlib.colormaps[cmap] if isinstance(cmap, str) else cmap
    norm = matplotlib.colors.Normalize(-limit, limit)
    return colormap(norm(values[mesh.faces].mean(axis=1)))


def _is_integer(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _layout(where, count, columns, view, size, titles, what: str = "indices"):
    """Check the grid options shared by the render functions (`what`: the argument drawn)."""
    if count == 0:
        raise RenderError(f"{where}: {what} is empty: nothing to draw; give at least one")
    if not _is_integer(columns) or columns < 1:
        raise RenderError(f"{where}: columns must be an integer >= 1, got {columns!r}")
    if view is not None:
        try:
            if isinstance(view, (str, bytes)) or len(view) != 2:
                raise TypeError
            elevation, azimuth = (float(angle) for angle in view)
        except (TypeError, ValueError):
            raise RenderError(
                f"{where}: view must be None (upright, the default) or a pair (elevation, "
                f"azimuth) in degrees, got {view!r}"
            ) from None
        if not (np.isfinite(elevation) and np.isfinite(azimuth)):
            raise RenderError(f"{where}: view angles must be finite, got {view!r}")
    if (
        isinstance(size, (bool, np.bool_))
        or not isinstance(size, Real)
        or not 0 < float(size) <= MAX_SIZE
    ):
        raise RenderError(
            f"{where}: size must be a number of inches per picture in (0, {MAX_SIZE:g}], got "
            f"{size!r}"
        )
    if titles is not None and (
        isinstance(titles, (str, bytes))
        or not isinstance(titles, Sequence)
        or len(titles) != count
        or not all(isinstance(title, str) for title in titles)
    ):
        raise RenderError(
            f"{where}: titles must be a list of {count} strings, one a picture, got {titles!r}"
        )
    rows = -(-count // min(int(columns), count))
    pixels = float(size) * DPI
    if pixels * min(int(columns), count) > MAX_PIXELS or pixels * rows > MAX_PIXELS:
        raise RenderError(
            f"{where}: a grid of {rows} x {min(int(columns), count)} pictures of {size!r} inches "
            f"is more than {MAX_PIXELS} pixels wide or high at {DPI} dpi; lower size or draw "
            "fewer pictures"
        )


def _check_cmap(where, cmap) -> None:
    import matplotlib

    if isinstance(cmap, matplotlib.colors.Colormap):
        return
    if not isinstance(cmap, str) or cmap not in matplotlib.colormaps:
        raise RenderError(
            f"{where}: cmap must be a matplotlib colormap or its name (e.g. 'coolwarm'), got "
            f"{cmap!r}"
        )


def _spectrum_indices(where, spectrum, indices, first: int) -> list[int]:
    """Check the spectrum and 1-based indices of the spectrum renderers (default: 15 from
    `first` on, as many as the spectrum holds)."""
    from .eigen import Spectrum

    if not isinstance(spectrum, Spectrum):
        raise RenderError(
            f"{where}: spectrum must be a Spectrum (ng.eigensolve), got {type(spectrum).__name__}"
        )
    if indices is None:
        return list(range(first, min(first + 14, spectrum.k) + 1))
    if isinstance(indices, (str, bytes)) or not isinstance(indices, (Sequence, range, np.ndarray)):
        raise RenderError(
            f"{where}: indices must be a sequence of 1-based eigenfunction indices, got {indices!r}"
        )
    indices = list(np.asarray(indices).ravel()) if isinstance(indices, np.ndarray) else indices
    for i in indices:
        if not _is_integer(i) or not 1 <= i <= spectrum.k:
            raise RenderError(
                f"{where}: indices must be 1-based eigenfunction indices in 1..{spectrum.k} (the "
                f"spectrum's k), got {i!r}"
            )
    return [int(i) for i in indices]


def _grid(count, columns, size):
    from matplotlib.figure import Figure

    columns = max(1, min(columns, count))
    rows = -(-count // columns)
    fig = Figure(figsize=(size * columns, size * rows))
    return fig, rows, columns


def _save(fig, path: Path, where: str) -> Path:
    with written_atomically(path, where) as partial:
        fig.tight_layout()
        fig.savefig(partial, dpi=DPI, format=path.suffix[1:].lower())
    return path


def _image_path(path, where: str) -> Path:
    from matplotlib.backend_bases import FigureCanvasBase

    formats = FigureCanvasBase.get_supported_filetypes()
    return output_path(path, [".png"] + sorted(f".{f}" for f in formats if f != "png"), where)


def render_functions(
    mesh,
    functions,
    path,
    *,
    titles=None,
    columns: int = 4,
    view=None,
    cmap="coolwarm",
    size: float = 3.0,
    nodal_lines: bool = True,
) -> Path:
    """A grid of pictures of vertex functions on a mesh, written as a PNG file.

    Parameters
    ----------
    mesh : Mesh
    functions : array_like, shape (n_vertices,) or (n_vertices, m)
        One column a picture; each is drawn with a color scale symmetric about 0 (blue negative,
        red positive, as in Reuter et al. 2009).
    path : str or Path
        The picture to write (PNG, or another format matplotlib writes, by the suffix).
    titles : list of str, optional
    columns : int
    view : None or (elevation, azimuth)
        None: upright, along the file's +y or +z on which the shape stands, else along the
        principal axis of its largest spread (see the module's docstring). A pair: degrees, as
        matplotlib's ``view_init`` (+z up).
    cmap : str or matplotlib Colormap
    size : float
        Inches per picture (at most `MAX_SIZE`).
    nodal_lines : bool
        Draw the zero set of each function (its P1 nodal set, `nodalgraph.nodal_set`) in black.

    Returns
    -------
    Path

    Raises
    ------
    RenderError
        `mesh` not a Mesh, `functions` not finite real values of shape (n_vertices, m) with
        m >= 1, bad `titles`, `columns`, `view`, `cmap`, `size` or `path` (see
        `nodalgraph.output.output_path`), or the file cannot be written. Nothing is written then.
    """
    from .mesh import Mesh
    from .nodal import nodal_set

    where = "render_functions"
    if not isinstance(mesh, Mesh):
        raise RenderError(f"{where}: mesh must be a nodalgraph.Mesh, got {type(mesh).__name__}")
    if isinstance(functions, np.ma.MaskedArray) and np.ma.is_masked(functions):
        raise RenderError(
            f"{where}: functions is a masked array with masked entries; a picture needs a value at "
            "every vertex: fill them (e.g. functions.filled(0))"
        )
    try:
        functions = np.asarray(functions)
        if np.iscomplexobj(functions) or functions.dtype.kind not in "biuf":
            raise TypeError(f"dtype {functions.dtype}")
        functions = functions.astype(np.float64)
    except (TypeError, ValueError) as exc:
        raise RenderError(
            f"{where}: functions must be real numbers, one a vertex ({mesh.n_vertices},) or "
            f"({mesh.n_vertices}, m), got {type(functions).__name__} ({exc})"
        ) from None
    if functions.ndim == 1:
        functions = functions[:, None]
    if functions.ndim != 2 or functions.shape[0] != mesh.n_vertices:
        raise RenderError(
            f"{where}: functions must have shape ({mesh.n_vertices},) or ({mesh.n_vertices}, m), "
            f"one value a vertex, got shape {functions.shape}"
        )
    count = functions.shape[1]
    _layout(where, count, columns, view, size, titles, "functions")
    _check_cmap(where, cmap)
    bad = np.flatnonzero(~np.isfinite(functions).all(axis=1))
    if bad.size:
        raise RenderError(
            f"{where}: functions are NaN or infinite at {bad.size} vertices, e.g. "
            f"{bad[:5].tolist()}"
        )
    path = _image_path(path, where)
    fig, rows, columns = _grid(count, columns, size)
    for i in range(count):
        ax = fig.add_subplot(rows, columns, i + 1)
        values = functions[:, i]
        # Scaled to the largest magnitude first: the nodal set and the colors of f and c f are
        # the same for every c > 0, and values near the float limits neither overflow nor vanish.
        limit = np.abs(values).max()
        if limit > 0:
            values = values / limit
        segments = faces = None
        if nodal_lines and values.any():  # a zero function has no nodal lines to draw
            nodal = nodal_set(mesh, values=values)
            segments, faces = nodal.points[nodal.segments], nodal.segment_faces
        _draw(ax, mesh, _function_rgba(mesh, values, cmap, 1.0), view, segments, faces)
        if titles is not None:
            ax.set_title(titles[i], fontsize=9)
    return _save(fig, path, where)


def render_segmentations(
    segmentations: Sequence,
    path,
    *,
    titles=None,
    colors: str = "sign",
    columns: int = 5,
    view=None,
    size: float = 3.0,
    nodal_lines: bool = True,
) -> Path:
    """A grid of pictures of segmentations (Reuter et al. 2009, Figures 7, 8, 10), as a PNG.

    Parameters
    ----------
    segmentations : sequence of NodalDecomposition, Segmentation or CutMesh
    path : str or Path
    titles : list of str, optional
        Default: "i = <index>, <n> domains" for decompositions.
    colors : {"sign", "domain"}
        Blue negative / red positive (the paper's colors), or one color a segment; segmentations
        without signs (overlays) are drawn by segment.
    columns, view, size
        As in `render_functions`.
    nodal_lines : bool
        Draw the nodal lines of decompositions.

    Returns
    -------
    Path

    Raises
    ------
    RenderError
        Items that are not segmentations, none at all, an unknown `colors`, bad `titles`,
        `columns`, `view`, `size` or `path`, or the file cannot be written.
    """
    from .nodal import NodalDecomposition
    from .segmentation import CutMesh, Segmentation, as_segmentation, segment_colors

    where = "render_segmentations"
    if isinstance(segmentations, (str, bytes)) or not isinstance(segmentations, Sequence):
        raise RenderError(
            f"{where}: segmentations must be a list of NodalDecomposition, Segmentation or "
            f"CutMesh values, got {type(segmentations).__name__}"
        )
    items = list(segmentations)
    for n, item in enumerate(items):
        if not isinstance(item, (NodalDecomposition, Segmentation, CutMesh)):
            raise RenderError(
                f"{where}: segmentations[{n}] must be a NodalDecomposition, Segmentation or "
                f"CutMesh, got {type(item).__name__}"
            )
    _layout(where, len(items), columns, view, size, titles, "segmentations")
    if not isinstance(colors, str) or colors not in ("sign", "domain"):
        raise RenderError(f"{where}: colors must be 'sign' or 'domain', got {colors!r}")
    path = _image_path(path, where)
    resolved = [as_segmentation(item) for item in items]
    fig, rows, columns = _grid(len(items), columns, size)
    for n, (item, segmentation) in enumerate(zip(items, resolved, strict=True)):
        ax = fig.add_subplot(rows, columns, n + 1)
        scheme = colors if segmentation.signs is not None else "domain"
        rgba = segment_colors(segmentation, scheme) / 255.0
        segments = faces = None
        if nodal_lines and isinstance(item, NodalDecomposition):
            nodal = item.nodal_set
            segments = nodal.points[nodal.segments]
            faces = np.asarray(item.parent_face)[nodal.segment_faces]
        _draw(ax, segmentation.mesh, rgba, view, segments, faces)
        if titles is not None:
            ax.set_title(titles[n], fontsize=9)
        elif isinstance(item, NodalDecomposition):
            ax.set_title(f"i = {item.index}, {item.n_domains} domains", fontsize=9)
    return _save(fig, path, where)


def render_nodal_domains(
    spectrum,
    path,
    *,
    indices=None,
    colors: str = "sign",
    titles=None,
    columns: int = 5,
    view=None,
    size: float = 3.0,
    nodal_lines: bool = True,
) -> Path:
    """The nodal domains of several eigenfunctions of a spectrum, as a grid (Figures 7, 8).

    Parameters
    ----------
    spectrum : Spectrum
    path : str or Path
    indices : sequence of int, optional
        1-based eigenfunction indices; default the first 15 (``1..min(15, k)``).
    colors : {"sign", "domain"}
    titles, columns, view, size, nodal_lines
        As in `render_segmentations`.

    Returns
    -------
    Path

    Raises
    ------
    RenderError
        `spectrum` not a Spectrum, indices that are not integers in ``1..k`` or none at all, and
        the errors of `render_segmentations`.
    """
    from .nodal import nodal_domains

    where = "render_nodal_domains"
    indices = _spectrum_indices(where, spectrum, indices, 1)
    if not indices:
        raise RenderError(f"{where}: indices is empty; give at least one eigenfunction index")
    _layout(where, len(indices), columns, view, size, titles)
    if not isinstance(colors, str) or colors not in ("sign", "domain"):
        raise RenderError(f"{where}: colors must be 'sign' or 'domain', got {colors!r}")
    _image_path(path, where)
    decompositions = [nodal_domains(spectrum, i) for i in indices]
    return render_segmentations(
        decompositions,
        path,
        colors=colors,
        titles=titles,
        columns=columns,
        view=view,
        size=size,
        nodal_lines=nodal_lines,
    )


def render_eigenfunctions(
    spectrum,
    path,
    *,
    indices=None,
    cmap="coolwarm",
    columns: int = 5,
    view=None,
    size: float = 3.0,
) -> Path:
    """Color maps of eigenfunctions and nodal lines in a grid (Reuter et al. 2009, Figure 10).

    The colors are the values at the mesh vertices; the nodal lines are those of
    `nodalgraph.nodal_domains` (for P2/P3 operators, of the interpolant on the DOF mesh, so they
    follow the higher-order function rather than its vertex values).

    Parameters
    ----------
    spectrum : Spectrum
    path : str or Path
    indices : sequence of int, optional
        1-based eigenfunction indices; default ``2..min(16, k)``.
    cmap : str or matplotlib Colormap
    columns, view, size
        As in `render_functions`.

    Returns
    -------
    Path

    Raises
    ------
    RenderError
        `spectrum` not a Spectrum, indices that are not integers in ``1..k``, none at all, bad
        `cmap`, `columns`, `view`, `size` or `path`, or the file cannot be written.
    """
    from .nodal import nodal_domains

    where = "render_eigenfunctions"
    indices = _spectrum_indices(where, spectrum, indices, 2)
    _layout(where, len(indices), columns, view, size, None)
    _check_cmap(where, cmap)
    path = _image_path(path, where)
    decompositions = [nodal_domains(spectrum, i) for i in indices]
    mesh = spectrum.operator.mesh
    fig, rows, columns = _grid(len(indices), columns, size)
    for n, (i, decomposition) in enumerate(zip(indices, decompositions, strict=True)):
        values = decomposition.values[: mesh.n_vertices]
        limit = np.abs(values).max() or 1.0
        nodal = decomposition.nodal_set
        faces = np.asarray(decomposition.parent_face)[nodal.segment_faces]
        ax = fig.add_subplot(rows, columns, n + 1)
        rgba = _function_rgba(mesh, values / limit, cmap, 1.0)
        _draw(ax, mesh, rgba, view, nodal.points[nodal.segments], faces)
        ax.set_title(f"i = {i}, lambda = {spectrum.eigenvalues[i - 1]:.4g}", fontsize=9)
    return _save(fig, path, where)


#: Marker area (points^2) of a node covering the whole surface in `render_graph_sequence`, per
#: square inch of picture (a disc a quarter of the picture wide); node areas are this times the
#: domain's area fraction.
GRAPH_NODE_AREA = 250.0


def render_graph_sequence(
    spectrum,
    path,
    *,
    sequence=None,
    indices=None,
    columns: int = 3,
    view=None,
    size: float = 3.0,
    nodal_lines: bool = True,
) -> Path:
    """Decomposition graphs drawn over the shape (Reuter et al. 2009, Figure 16), as a PNG.

    Each picture shows an eigenfunction's nodal domains in pale sign colours (blue negative, red
    positive) with its decomposition graph ``G_i`` over them: a node at each domain's centroid,
    its area proportional to the domain's area (`GRAPH_NODE_AREA` per square inch at area
    fraction 1, and at least 4 points^2 so that small domains stay visible), coloured by sign;
    solid black lines for adjacent domains (a shared nodal line), dashed grey ones for domains
    that touch only at a point (``point_contacts``), dotted grey ones for domains of one sign
    across a zero edge (``same_sign_contacts``). Nodes are drawn far to near.

    Parameters
    ----------
    spectrum : Spectrum
        Where the eigenfunctions live (the mesh and the domains' faces come from it).
    path : str or Path
    sequence : GraphSequence, optional
        The graphs to draw, computed from `spectrum` (e.g. read back from JSON); default
        ``graph_sequence(spectrum, indices)``.
    indices : sequence of int, optional
        1-based eigenfunction indices; default all of `sequence`'s, or without a sequence the
        first nine of `nodalgraph.graphs.default_indices` (nine, as in Figure 16).
    columns, view, size, nodal_lines
        As in `render_segmentations`.

    Returns
    -------
    Path

    Raises
    ------
    RenderError
        `spectrum` not a Spectrum, `sequence` not a GraphSequence of that spectrum (another
        operator kind, area, eigenvalue or domain count), indices that are not integers in
        ``1..k`` or not in `sequence`, bad `columns`, `view`, `size` or `path`, or the file
        cannot be written.
    """
    from .errors import NodalError
    from .graphs import GraphSequence, default_indices, eigenfunction_domains, graph_sequence
    from .segmentation import segment_colors

    where = "render_graph_sequence"
    if not isinstance(nodal_lines, (bool, np.bool_)):
        raise RenderError(f"{where}: nodal_lines must be True or False, got {nodal_lines!r}")
    if sequence is not None and not isinstance(sequence, GraphSequence):
        raise RenderError(
            f"{where}: sequence must be a GraphSequence (ng.graph_sequence), got "
            f"{type(sequence).__name__}"
        )
    from .eigen import Spectrum

    if not isinstance(spectrum, Spectrum):
        raise RenderError(
            f"{where}: spectrum must be a Spectrum (ng.eigensolve), got {type(spectrum).__name__}"
        )
    if indices is not None:
        indices = _spectrum_indices(where, spectrum, indices, 2)
        if len(set(indices)) != len(indices):
            raise RenderError(f"{where}: indices must not repeat, got {indices}")
    else:
        if sequence is not None:
            indices = sequence.indices.tolist()
        else:
            try:
                indices = default_indices(spectrum)[:9].tolist()
            except NodalError as exc:
                raise RenderError(f"{where}: {exc}; give indices") from None
    _layout(where, len(indices), columns, view, size, None)
    path = _image_path(path, where)
    if sequence is None:
        sequence = graph_sequence(spectrum, indices)
    mesh = spectrum.operator.mesh
    if sequence.operator_kind != spectrum.operator.kind or sequence.area != mesh.area:
        raise RenderError(
            f"{where}: sequence was computed with a {sequence.operator_kind!r} operator on a "
            f"surface of area {sequence.area:.6g}, spectrum with {spectrum.operator.kind!r} on "
            f"area {mesh.area:.6g}; pass the spectrum the sequence came from"
        )
    for i in indices:
        if i not in sequence.indices:
            raise RenderError(
                f"{where}: index {i} is not in the sequence (indices "
                f"{sequence.indices.tolist()}); choose indices from it"
            )
    domains = eigenfunction_domains(spectrum, indices)
    right, up, eye = _view_frame(mesh, view)
    fig, rows, columns = _grid(len(indices), columns, size)
    for n, (i, decomposition) in enumerate(domains.items()):
        graph = sequence.graph(i)
        if (
            graph.graph["eigenvalue"] != spectrum.eigenvalues[i - 1]
            or graph.number_of_nodes() != decomposition.n_domains
        ):
            raise RenderError(
                f"{where}: G_{i} of the sequence does not match eigenfunction {i} of the "
                "spectrum (another eigenvalue or domain count); pass the spectrum the sequence "
                "came from"
            )
        rgba = segment_colors(decomposition, "sign") / 255.0
        rgba[:, :3] = 1.0 - 0.45 * (1.0 - rgba[:, :3])  # pale, so that the graph stands out
        segments = faces = None
        if nodal_lines:
            nodal = decomposition.nodal_set
            segments = nodal.points[nodal.segments]
            faces = np.asarray(decomposition.parent_face)[nodal.segment_faces]
        ax = fig.add_subplot(rows, columns, n + 1)
        to_screen = _draw(ax, mesh, rgba, view, segments, faces)
        centroids = np.array([c for _, c in graph.nodes(data="centroid")]).reshape(-1, 3)
        screen = to_screen(centroids)
        for pairs, style in (
            (graph.graph["point_contacts"], {"color": "0.35", "linestyle": "--", "lw": 1.2}),
            (
                [(d, e) for d, e, _ in graph.graph.get("same_sign_contacts", ())],
                {"color": "0.35", "linestyle": ":", "lw": 1.6},
            ),
            (list(graph.edges), {"color": "black", "linestyle": "-", "lw": 2.0}),
        ):
            for d, e in pairs:
                ax.plot(*screen[[d, e]].T, zorder=3, clip_on=False, **style)
        order = np.argsort(centroids @ eye, kind="stable")
        fractions = np.array([f for _, f in graph.nodes(data="area_fraction")])
        signs = np.array([s for _, s in graph.nodes(data="sign")])
        ax.scatter(
            screen[order, 0],
            screen[order, 1],
            s=np.maximum(GRAPH_NODE_AREA * size**2 * fractions[order], 4.0),
            c=np.where(signs[order, None] > 0, [[0.82, 0.18, 0.16]], [[0.18, 0.33, 0.78]]),
            edgecolors="black",
            linewidths=0.8,
            zorder=4,
            clip_on=False,
        )
        ax.set_title(
            f"G_{i}: {_count(graph.number_of_nodes(), 'node')}, "
            f"{_count(graph.number_of_edges(), 'edge')}\n"
            f"lambda = {spectrum.eigenvalues[i - 1]:.4g}",
            fontsize=8,
        )
    return _save(fig, path, where)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"
