"""Built-in shapes with known spectra: icospheres and triangulated rectangles.

These are the meshes of the tests, the demo and the correctness study. Spheres come from
trimesh's primitives; the rectangle is a structured grid, built here because it is two lines of
NumPy and its vertex layout (which vertices lie on which grid line) is what the tests rely on.
"""

from __future__ import annotations

import numpy as np

from .errors import MeshError
from .mesh import Mesh

#: The most faces a built-in shape is built with: far above what the tests, the demo and the
#: studies build (icosphere(7) has 327,680), so that a larger request, almost always a slip,
#: fails at once with the limit instead of exhausting memory first.
MAX_FACES = 10_000_000


def _check_size(where: str, n_faces, request: str, largest: str) -> None:
    """A MeshError, before any allocation, when a shape would have more than `MAX_FACES`."""
    if isinstance(n_faces, str) or n_faces > MAX_FACES:
        count = n_faces if isinstance(n_faces, str) else f"{n_faces:,}"
        raise MeshError(
            f"{where}: {request} would make {count} faces, above the limit of "
            f"{MAX_FACES:,} (nodalgraph.shapes.MAX_FACES); {largest}"
        )


def _count(where: str, name: str, value, minimum: int) -> int:
    """`value` as an int >= `minimum`, or a MeshError naming the argument."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise MeshError(f"{where}: {name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise MeshError(f"{where}: {name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


#: Lengths a shape accepts: inside them every face area of the built shapes is a normal double
#: (`Mesh` refuses coordinates whose squared edge lengths leave about [1e-296, 1e308]).
LENGTH_RANGE = (1e-140, 1e150)


def _length(where: str, name: str, value) -> float:
    """`value` as a positive finite float in `LENGTH_RANGE`, or a MeshError naming it."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
        raise MeshError(f"{where}: {name} must be a positive number, got {value!r}")
    if np.iscomplexobj(value) or not (np.isfinite(value) and value > 0):
        raise MeshError(f"{where}: {name} must be positive and finite, got {value!r}")
    low, high = LENGTH_RANGE
    if not low <= float(value) <= high:
        raise MeshError(
            f"{where}: {name} must lie in [{low:g}, {high:g}] (face areas stay normal doubles), "
            f"got {value!r}; scale the mesh afterwards if you need another size"
        )
    return float(value)


def icosphere(subdivisions: int = 3, radius: float = 1.0) -> Mesh:
    """Geodesic sphere: the icosahedron split `subdivisions` times, projected on the sphere.

    Parameters
    ----------
    subdivisions : int
        0 gives 12 vertices; each step multiplies the faces by 4 (3: 642, 4: 2,562, 5: 10,242,
        6: 40,962, 7: 163,842 vertices).
    radius : float
        Positive.

    Returns
    -------
    Mesh

    Raises
    ------
    MeshError
        `subdivisions` not an integer >= 0 (bools and floats are refused; NumPy integers are
        accepted), `radius` not positive and finite, or more than `MAX_FACES` faces asked for
        (subdivisions above 9).
    """
    import trimesh

    subdivisions = _count("icosphere", "subdivisions", subdivisions, 0)
    radius = _length("icosphere", "radius", radius)
    largest = int(np.log(MAX_FACES / 20) / np.log(4))
    _check_size(
        "icosphere",
        20 * 4**subdivisions if subdivisions <= 32 else f"20 * 4**{subdivisions}",
        f"subdivisions={subdivisions}",
        f"use subdivisions <= {largest}",
    )
    # The unit sphere, scaled here: trimesh merges vertices closer than 1e-8 while it builds, so
    # a tiny radius passed to it would collapse the faces.
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    vertices = sphere.vertices if radius == 1.0 else sphere.vertices * radius
    return Mesh(vertices, sphere.faces, name=f"icosphere({subdivisions})")


def rectangle(
    a: float = 1.0,
    b: float = 2.0,
    nx: int = 20,
    ny: int = 40,
    *,
    jitter: float = 0.0,
    grading: float = 0.0,
    diagonals: str = "alternate",
    random_state: int | None = 0,
) -> Mesh:
    """Triangulated rectangle [0, a] x [0, b] in the plane z = 0.

    Parameters
    ----------
    a, b : float
        Side lengths along x and y.
    nx, ny : int
        Number of grid cells along x and y (the mesh has (nx+1)(ny+1) vertices).
    jitter : float
        Interior vertices are moved by a uniform random offset of up to `jitter` times the cell
        size in each direction (boundary vertices slide only along their side; corners stay).
        Below 0.25 no triangle can flip (the three corners of a right triangle of legs h move
        towards its hypotenuse by at most 2 sqrt(2) jitter h, less than its height h / sqrt(2));
        up to 0.5 is accepted as long as no triangle of the drawn mesh flips, checked.
    grading : float
        Grid lines at x = a g(s), y = b g(t) for uniform s, t in [0, 1], with
        g(s) = s (1 - grading (1 - s)): cells shrink towards x = 0 and y = 0 (by a factor
        1 - grading at the corner); 0 gives a uniform grid. Must lie in [0, 1).
    diagonals : {"alternate", "right"}
        How each cell is split: alternating diagonals (a criss-cross-free, symmetric pattern) or
        all along the same diagonal.
    random_state : int or None
        Seed of the jitter (an integer >= 0).

    Returns
    -------
    Mesh

    Raises
    ------
    MeshError
        Side lengths not positive and finite, cell counts not integers >= 1 (or more than
        `MAX_FACES` faces), `jitter` or `grading` out of range, an unknown `diagonals`, or a
        jitter that flipped triangles.
    """
    a, b = _length("rectangle", "a", a), _length("rectangle", "b", b)
    nx, ny = _count("rectangle", "nx", nx, 1), _count("rectangle", "ny", ny, 1)
    _check_size("rectangle", 2 * nx * ny, f"nx={nx}, ny={ny}", "use fewer cells (2 nx ny faces)")
    for name, value in (("jitter", jitter), ("grading", grading)):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
            raise MeshError(f"rectangle: {name} must be a number, got {value!r}")
    if not 0.0 <= jitter < 0.5:
        raise MeshError(f"rectangle: jitter must lie in [0, 0.5), got {jitter}")
    if not 0.0 <= grading < 1.0:
        raise MeshError(f"rectangle: grading must lie in [0, 1), got {grading}")
    if random_state is not None and (
        isinstance(random_state, (bool, np.bool_))
        or not isinstance(random_state, (int, np.integer))
        or random_state < 0
    ):
        raise MeshError(
            f"rectangle: random_state must be None or an integer >= 0, got {random_state!r}"
        )
    if diagonals not in ("alternate", "right"):
        raise MeshError(f"rectangle: diagonals must be 'alternate' or 'right', got {diagonals!r}")
    s = np.linspace(0.0, 1.0, nx + 1)
    t = np.linspace(0.0, 1.0, ny + 1)
    # g(s) = s (1 - grading (1 - s)) is monotone for grading < 1 with g(0)=0, g(1)=1.
    xs = a * s * (1.0 - grading * (1.0 - s))
    ys = b * t * (1.0 - grading * (1.0 - t))
    x, y = np.meshgrid(xs, ys, indexing="ij")
    if jitter > 0:
        rng = np.random.default_rng(random_state)
        hx = np.diff(xs).min()
        hy = np.diff(ys).min()
        dx = rng.uniform(-jitter, jitter, x.shape) * hx
        dy = rng.uniform(-jitter, jitter, y.shape) * hy
        dx[[0, -1], :] = 0.0
        dy[:, [0, -1]] = 0.0
        x = x + dx
        y = y + dy
    vertices = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    i, j = i.ravel(), j.ravel()
    v00 = i * (ny + 1) + j
    v10 = (i + 1) * (ny + 1) + j
    v01 = v00 + 1
    v11 = v10 + 1
    flip = ((i + j) % 2 == 1) if diagonals == "alternate" else np.zeros(i.size, dtype=bool)
    tri_a = np.where(
        flip[:, None], np.column_stack([v00, v10, v01]), np.column_stack([v00, v10, v11])
    )
    tri_b = np.where(
        flip[:, None], np.column_stack([v10, v11, v01]), np.column_stack([v00, v11, v01])
    )
    faces = np.concatenate([tri_a, tri_b])
    # Every triangle above is counter-clockwise before jitter; a jittered one that is not flipped.
    p = vertices[faces]
    signed = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (
        p[:, 2, 0] - p[:, 0, 0]
    )
    flipped = np.flatnonzero(signed <= 0)
    if flipped.size:
        raise MeshError(
            f"rectangle: jitter={jitter} flipped {flipped.size} triangles (first faces "
            f"{flipped[:5].tolist()}); use jitter < 0.25, which never flips, or another seed"
        )
    return Mesh(vertices, faces, name=f"rectangle({a}x{b}, {nx}x{ny})")
