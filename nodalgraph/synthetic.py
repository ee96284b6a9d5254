"""A built-in classified collection of closed, manifold, one-piece triangle meshes.

Each family is an implicit surface: a smooth union of tori, ellipsoids, capsules and cylinders
(polynomial smooth minimum, Quilez 2013), with a small band-limited noise, evaluated on a grid
and meshed by scikit-image's marching cubes (Lewiner et al. 2003, a topologically consistent
variant of Lorensen and Cline 1987). Every model is drawn with its own proportions, pose (joint
angles, a random rotation and scale) and tessellation (grid spacing per axis, grid offset, target
vertex count), is repaired with `clean_mesh` and validated by `Mesh`; a model whose mesh is not
closed, manifold, in one piece and of the family's genus is drawn again.

Everything is a function of a seed: model ``i`` of class ``c`` in the collection of seed ``s``
is built from ``numpy.random.SeedSequence([s, crc32(c), i])``, so the same seed gives
byte-identical arrays in any process, whatever else the collection holds.

The collection is the default data of the retrieval demo and of many tests; `write_collection`
writes it in the layout of the real data sets (``meshes/<id>.off`` and ``labels.csv``).
"""

from __future__ import annotations

import csv
import os
import warnings
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from .errors import MeshError
from .mesh import Mesh, clean_mesh

#: Vertex-count multiplier range: model targets are drawn uniformly in this range times
#: ``resolution``, so tessellations differ within a class.
_TARGET_SPREAD = (0.65, 1.35)

#: A tube is resolved when its radius spans this many grid cells (about 8 vertices around it).
_CELLS_PER_RADIUS = 1.3

#: Attempts before giving up on a model. Failures (about 1 in 100 figures) are limbs that touch
#: (a handle) or come apart, so each attempt draws a new shape, on a slightly finer grid.
_ATTEMPTS = 6

#: Nodes per side of the first pass over the bounding cube (where the shape is, its area).
_COARSE = 24

#: The fine grid is evaluated exactly on every _STRIDE-th node and near the surface.
_STRIDE = 3

#: The six sides of a grid, as index expressions.
_GRID_SIDES = tuple(
    tuple(slice(None) if d != axis else end for d in range(3))
    for axis in range(3)
    for end in (0, -1)
)

#: Smallest `resolution`: a floor against meshes too coarse for a spectrum (thin parts are
#: refined whatever the resolution, see _CELLS_PER_RADIUS).
_MIN_RESOLUTION = 500

#: Largest `resolution`. The sampling grid grows as resolution**1.5 (vertices cover a surface,
#: nodes fill its bounding box): at 100,000 vertices it holds some 10**7 nodes, a few hundred MB
#: of float64 per array; ten times more would need tens of gigabytes.
MAX_RESOLUTION = 100_000

#: Most vertices a collection may hold in total (``n_per_class * classes * resolution``): 50
#: million, a few gigabytes of meshes with their cached topology.
MAX_COLLECTION_VERTICES = 50_000_000


# --- implicit primitives over points q of shape (n, 3) -------------------------------------


def _smin(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth minimum (Quilez 2013): equals min(a, b) where |a - b| >= k."""
    h = np.maximum(k - np.abs(a - b), 0.0) / k
    return np.minimum(a, b) - 0.25 * k * h * h


def _smax(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    return -_smin(-a, -b, k)


def _union(values: Sequence[np.ndarray], k: float) -> np.ndarray:
    result = values[0]
    for value in values[1:]:
        result = _smin(result, value, k)
    return result


def _dot_rows(q: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """q @ matrix through einsum's own loops: no BLAS kernel, whose blocking (and so rounding)
    may depend on the thread count."""
    return np.einsum("ij,jk->ik", q, matrix)


def _norm(q: np.ndarray) -> np.ndarray:
    return np.sqrt(q[:, 0] ** 2 + q[:, 1] ** 2 + q[:, 2] ** 2)


def _ellipsoid(q: np.ndarray, centre, radii) -> np.ndarray:
    """Distance bound to an axis-aligned ellipsoid: k0 (k0 - 1) / k1 (Quilez 2008)."""
    radii = np.asarray(radii, dtype=float)
    local = (q - np.asarray(centre, dtype=float)) / radii
    k0 = _norm(local)
    k1 = _norm(local / radii)
    return k0 * (k0 - 1.0) / np.maximum(k1, 1e-12)


def _capsule(q: np.ndarray, a, b, radius_a: float, radius_b: float) -> np.ndarray:
    """Distance to segment ab minus a radius interpolated along it (a tapered capsule)."""
    a = np.asarray(a, dtype=float)
    ab = np.asarray(b, dtype=float) - a
    rel = q - a
    t = np.clip((rel[:, 0] * ab[0] + rel[:, 1] * ab[1] + rel[:, 2] * ab[2]) / (ab @ ab), 0, 1)
    return _norm(rel - t[:, None] * ab) - (radius_a + t * (radius_b - radius_a))


def _chain(q: np.ndarray, points: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Union of capsules along a polyline (a limb): joints share a radius, so it is smooth."""
    parts = [
        _capsule(q, points[i], points[i + 1], radii[i], radii[i + 1])
        for i in range(len(points) - 1)
    ]
    return np.minimum.reduce(parts)


def _torus(q: np.ndarray, centre, frame: np.ndarray, major: float, minor: float) -> np.ndarray:
    """Exact distance to a torus around the third column of `frame` (a rotation matrix)."""
    local = _dot_rows(q - np.asarray(centre, dtype=float), frame)
    ring = np.sqrt(local[:, 0] ** 2 + local[:, 1] ** 2) - major
    return np.sqrt(ring**2 + local[:, 2] ** 2) - minor


def _cylinder(q: np.ndarray, radius: float, z_low: float, z_high: float, rounding: float):
    """Distance to a vertical capped cylinder with edges rounded by `rounding`."""
    half = 0.5 * (z_high - z_low) - rounding
    dr = np.sqrt(q[:, 0] ** 2 + q[:, 1] ** 2) - (radius - rounding)
    dz = np.abs(q[:, 2] - 0.5 * (z_low + z_high)) - half
    outside = np.sqrt(np.maximum(dr, 0.0) ** 2 + np.maximum(dz, 0.0) ** 2)
    return outside + np.minimum(np.maximum(dr, dz), 0.0) - rounding


def _rotation(axis, angle: float) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    axis = np.asarray(axis, dtype=float)
    return Rotation.from_rotvec(angle * axis / np.linalg.norm(axis)).as_matrix()


def _noise(rng: np.random.Generator, amplitude: float, frequency: float, terms: int = 8):
    """Band-limited noise bounded by `amplitude`: a random sum of plane waves with wave numbers
    near `frequency`."""
    directions = rng.normal(size=(terms, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    waves = directions * (frequency * rng.uniform(0.7, 1.3, terms))[:, None]
    phases = rng.uniform(0.0, 2.0 * np.pi, terms)
    weights = rng.normal(size=terms)
    weights *= amplitude / np.abs(weights).sum()  # |noise| <= amplitude everywhere

    def noise(q: np.ndarray) -> np.ndarray:
        return (np.sin(_dot_rows(q, waves.T) + phases) * weights).sum(axis=1)

    return noise


# --- the families ----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Implicit:
    """A drawn shape: f < 0 inside, within `radius` of the origin, no part thinner than
    `thinnest` (a tube radius), |grad f| <= `slope`."""

    function: Callable[[np.ndarray], np.ndarray]
    radius: float
    thinnest: float
    slope: float = 1.5  # the sampling stays exact for true slopes up to 2 / sqrt(3) times it


def _with_noise(rng, shape_function, amplitude=0.03, frequency=5.0):
    noise = _noise(rng, rng.uniform(0.5, 1.0) * amplitude, frequency)
    return lambda q: shape_function(q) + noise(q)


def _ring_frame(rng, tilt: float) -> np.ndarray:
    return _rotation([1.0, 0.0, 0.0], rng.uniform(-tilt, tilt))


def _tori(rng, count: int) -> _Implicit:
    """`count` rings in a chain (bent for three), each overlapping the next: genus `count`."""
    majors = rng.uniform(0.7, 0.95, count)
    minors = majors * rng.uniform(0.27, 0.38, count)
    # Ring 0 in the middle, ring 1 to its right, ring 2 to its left, both raised by `bend`. The
    # centre distance is below the sum of the ring radii: the tubes cross, the holes stay apart.
    bend = rng.uniform(0.0, 0.45) if count == 3 else 0.0
    sides = [
        np.array([np.cos(bend), np.sin(bend), 0.0]),
        np.array([-np.cos(bend), np.sin(bend), 0.0]),
    ]
    centres = [np.zeros(3)]
    for i in range(1, count):
        gap = (majors[0] + majors[i]) * rng.uniform(0.78, 0.88)
        centres.append(gap * sides[i - 1])
    centres = np.array(centres)
    centres -= centres.mean(axis=0)
    frames = [_ring_frame(rng, 0.25) for _ in range(count)]
    stretch = np.array([1.0, rng.uniform(0.85, 1.15), 1.0])
    blend = rng.uniform(0.05, 0.15)

    def function(q):
        q = q / stretch
        parts = [
            _torus(q, c, f, R, r)
            for c, f, R, r in zip(centres, frames, majors, minors, strict=True)
        ]
        return _union(parts, blend) * stretch.min()

    radius = (np.linalg.norm(centres, axis=1) + majors + minors).max() * 1.2 + 0.1
    return _Implicit(_with_noise(rng, function), radius, minors.min() * 0.85)


def _ellipsoid_family(rng) -> _Implicit:
    radii = np.array([1.0, rng.uniform(0.55, 0.9), rng.uniform(0.35, 0.7)])
    return _Implicit(
        _with_noise(rng, lambda q: _ellipsoid(q, np.zeros(3), radii)), 1.2, radii.min()
    )


def _blob(rng) -> _Implicit:
    """A core sphere with 5 to 8 overlapping lumps around it, blended, and a wavy noise."""
    core = rng.uniform(0.6, 0.7)
    count = int(rng.integers(5, 9))
    directions = rng.normal(size=(count, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    centres = directions * rng.uniform(0.4, 0.6, count)[:, None]
    radii = rng.uniform(0.3, 0.45, count)
    waves = _noise(rng, rng.uniform(0.1, 0.15), rng.uniform(2.5, 3.5), terms=6)
    blend = rng.uniform(0.15, 0.25)

    def function(q):
        lumps = [_norm(q) - core] + [_norm(q - c) - r for c, r in zip(centres, radii, strict=True)]
        return _union(lumps, blend) - waves(q)

    return _Implicit(_with_noise(rng, function), 1.4, 0.3)


def _capsule_family(rng) -> _Implicit:
    length = rng.uniform(1.6, 2.8)
    radius = rng.uniform(0.3, 0.45)
    bend = rng.uniform(0.0, 0.45)
    half = 0.5 * length
    ends = np.array(
        [[-half, 0.0, 0.0], [0.0, 0.0, 0.0], [half * np.cos(bend), half * np.sin(bend), 0]]
    )
    radii = radius * rng.uniform(0.85, 1.15, 3)
    return _Implicit(
        _with_noise(rng, lambda q: _chain(q, ends, radii)), half + radii.max() + 0.2, radius
    )


def _cup(rng) -> _Implicit:
    outer = rng.uniform(0.42, 0.55)
    height = rng.uniform(0.9, 1.3)
    wall = rng.uniform(0.17, 0.22)
    handle_major = height * rng.uniform(0.26, 0.34)
    handle_minor = rng.uniform(0.1, 0.13)
    handle_centre = np.array([outer + 0.55 * handle_major, 0.0, 0.5 * height])
    handle_frame = _rotation([1.0, 0.0, 0.0], 0.5 * np.pi)  # ring in the xz plane
    taper = rng.uniform(0.0, 0.15)

    def function(q):
        widen = 1.0 + taper * (q[:, 2] / height - 0.5)
        flared = np.column_stack([q[:, 0] / widen, q[:, 1] / widen, q[:, 2]])
        body = _cylinder(flared, outer, 0.0, height, 0.06)
        handle = _torus(q, handle_centre, handle_frame, handle_major, handle_minor)
        solid = _smin(body, handle, 0.06)
        cavity = _cylinder(flared, outer - wall, wall, height + outer, 0.05)
        return _smax(solid, -cavity, 0.04)

    radius = np.hypot(outer + 1.6 * handle_major + handle_minor, height) + 0.2
    centred = _with_noise(rng, function, amplitude=0.02)
    shift = np.array([0.0, 0.0, 0.5 * height])
    # A slab is resolved with fewer cells across than a tube: 0.6 wall counts as a radius.
    return _Implicit(lambda q: centred(q + shift), radius, min(0.6 * wall, handle_minor))


def _limb(start, directions, lengths, radii) -> tuple[np.ndarray, np.ndarray]:
    points = [np.asarray(start, dtype=float)]
    for direction, length in zip(directions, lengths, strict=True):
        points.append(points[-1] + length * np.asarray(direction) / np.linalg.norm(direction))
    return np.array(points), np.asarray(radii, dtype=float)


def _figure(parts: list[tuple[np.ndarray, np.ndarray]], bodies, blend: float):
    """Smooth union of ellipsoid bodies and capsule-chain limbs."""

    def function(q):
        values = [_ellipsoid(q, c, r) for c, r in bodies]
        values += [_chain(q, points, radii) for points, radii in parts]
        return _union(values, blend)

    return function


def _bounds(parts, bodies) -> float:
    reach = [np.linalg.norm(p, axis=1).max() + r.max() for p, r in parts]
    reach += [np.linalg.norm(c) + np.max(r) for c, r in bodies]
    return max(reach) + 0.2


def _biped(rng) -> _Implicit:
    torso = rng.uniform(0.75, 1.0)
    girth = rng.uniform(0.2, 0.27)
    bodies = [
        (
            np.array([0.0, 0.0, 0.5 * torso]),
            np.array([girth, 0.7 * girth, 0.5 * torso + 0.5 * girth]),
        )
    ]
    head_radius = rng.uniform(0.15, 0.21)
    head_dir = _rotation(rng.normal(size=3), rng.uniform(0.0, 0.35)) @ np.array([0.0, 0.0, 1.0])
    neck_base = np.array([0.0, 0.0, torso + 0.3 * girth])
    head_centre = neck_base + head_dir * (head_radius + rng.uniform(0.08, 0.15))
    bodies.append((head_centre, np.full(3, head_radius)))
    parts = [(np.array([neck_base - [0, 0, 0.1], head_centre]), np.full(2, 0.09))]
    arm_radius = rng.uniform(0.08, 0.1)
    leg_radius = rng.uniform(0.1, 0.12)
    down = np.array([0.0, 0.0, -1.0])
    for side in (-1.0, 1.0):
        # Arms: abduction away from the torso, flexion forward, elbow bending forward.
        pose = _rotation([1, 0, 0], rng.uniform(-0.6, 1.0)) @ _rotation(
            [0, side, 0], -rng.uniform(0.5, 1.4)
        )
        elbow = pose @ _rotation([1, 0, 0], rng.uniform(0.0, 1.4))
        shoulder = np.array([side * (girth + 0.03), 0.0, torso - 0.05])
        parts.append(
            _limb(
                shoulder,
                [pose @ down, elbow @ down],
                rng.uniform(0.32, 0.42, 2),
                arm_radius * np.array([1.0, 0.9, 0.8]),
            )
        )
        pose = _rotation([1, 0, 0], rng.uniform(-0.5, 0.7)) @ _rotation(
            [0, side, 0], -rng.uniform(0.05, 0.35)
        )
        knee = pose @ _rotation([1, 0, 0], -rng.uniform(0.0, 1.2))
        hip = np.array([side * 0.5 * girth, 0.0, -0.1 * girth])
        parts.append(
            _limb(
                hip,
                [pose @ down, knee @ down],
                rng.uniform(0.42, 0.52, 2),
                leg_radius * np.array([1.0, 0.9, 0.8]),
            )
        )
    centre = np.array([0.0, 0.0, 0.4 * torso])
    parts = [(p - centre, r) for p, r in parts]
    bodies = [(c - centre, r) for c, r in bodies]
    function = _figure(parts, bodies, rng.uniform(0.05, 0.08))
    return _Implicit(_with_noise(rng, function), _bounds(parts, bodies), 0.8 * arm_radius)


def _quadruped(rng) -> _Implicit:
    length = rng.uniform(1.0, 1.4)
    girth = rng.uniform(0.2, 0.27)
    bodies = [(np.zeros(3), np.array([0.5 * length + 0.3 * girth, 0.85 * girth, girth]))]
    leg_radius = rng.uniform(0.09, 0.11)
    down = np.array([0.0, 0.0, -1.0])
    parts = []
    for front in (-1.0, 1.0):
        for side in (-1.0, 1.0):
            # Swing in the sagittal plane (front legs reach forward more than back), knee bend.
            swing = rng.uniform(-0.5, 0.25) if front > 0 else rng.uniform(-0.25, 0.5)
            pose = _rotation([0, 1, 0], -front * swing) @ _rotation(
                [1, 0, 0], side * rng.uniform(0.0, 0.2)
            )
            knee = pose @ _rotation([0, 1, 0], front * rng.uniform(0.0, 0.8))
            hip = np.array([front * 0.38 * length, side * 0.55 * girth, -0.5 * girth])
            parts.append(
                _limb(
                    hip,
                    [pose @ down, knee @ down],
                    rng.uniform(0.33, 0.42, 2),
                    leg_radius * np.array([1.0, 0.9, 0.8]),
                )
            )
    neck_angle = rng.uniform(0.3, 1.1)
    neck_base = np.array([0.45 * length, 0.0, 0.3 * girth])
    neck_dir = np.array([np.cos(neck_angle), rng.uniform(-0.3, 0.3), np.sin(neck_angle)])
    neck, neck_radii = _limb(neck_base, [neck_dir], [rng.uniform(0.3, 0.45)], [0.12, 0.1])
    parts.append((neck, neck_radii))
    head = rng.uniform(0.13, 0.18)
    head_dir = _rotation([0, 1, 0], rng.uniform(-0.3, 0.5)) @ np.array([1.0, 0.0, 0.0])
    bodies.append((neck[-1] + 0.6 * head * head_dir, np.array([1.5 * head, head, head])))
    tail_angle = rng.uniform(-0.6, 0.9)
    tail_dir = np.array([-np.cos(tail_angle), rng.uniform(-0.3, 0.3), np.sin(tail_angle)])
    tail_bend = _rotation([0, 1, 0], rng.uniform(-0.5, 0.5))
    tail = _limb(
        [-0.5 * length, 0.0, 0.2 * girth],
        [tail_dir, tail_bend @ tail_dir],
        rng.uniform(0.2, 0.3, 2),
        [0.1, 0.085, 0.075],
    )
    parts.append(tail)
    centre = np.array([0.0, 0.0, -0.25])
    parts = [(p - centre, r) for p, r in parts]
    bodies = [(c - centre, r) for c, r in bodies]
    function = _figure(parts, bodies, rng.uniform(0.05, 0.08))
    return _Implicit(_with_noise(rng, function), _bounds(parts, bodies), 0.075)


def _starfish(rng) -> _Implicit:
    body = rng.uniform(0.3, 0.38)
    bodies = [(np.zeros(3), np.array([body, body, rng.uniform(0.16, 0.22)]))]
    parts = []
    start_azimuth = rng.uniform(0.0, 2.0 * np.pi)
    for arm in range(5):
        azimuth = start_azimuth + 2.0 * np.pi * arm / 5 + rng.uniform(-0.15, 0.15)
        elevation = rng.uniform(-0.3, 0.3)
        directions = []
        for _ in range(3):
            directions.append(
                [
                    np.cos(azimuth) * np.cos(elevation),
                    np.sin(azimuth) * np.cos(elevation),
                    np.sin(elevation),
                ]
            )
            azimuth += rng.uniform(-0.12, 0.12)
            elevation += rng.uniform(-0.4, 0.4)
        parts.append(
            _limb(
                np.zeros(3),
                directions,
                [body + 0.05, *rng.uniform(0.25, 0.35, 2)],
                rng.uniform(0.9, 1.1) * np.array([0.16, 0.14, 0.11, 0.085]),
            )
        )
    function = _figure(parts, bodies, rng.uniform(0.05, 0.08))
    return _Implicit(_with_noise(rng, function), _bounds(parts, bodies), 0.075)


def _random_direction(rng) -> np.ndarray:
    direction = rng.normal(size=3)
    return direction / np.linalg.norm(direction)


def _protrusions(rng, count: int) -> _Implicit:
    radii = np.array([rng.uniform(0.6, 0.8), rng.uniform(0.5, 0.7), rng.uniform(0.45, 0.6)])
    bodies = [(np.zeros(3), radii)]
    directions = [_random_direction(rng)]
    while len(directions) < count:
        candidate = _random_direction(rng)
        if candidate @ directions[0] < 0.4:  # at least ~66 degrees apart
            directions.append(candidate)
    parts = []
    for direction in directions:
        bend = _rotation(np.cross(direction, _random_direction(rng)), rng.uniform(0.0, 0.5))
        length = rng.uniform(0.45, 0.8)
        radius = rng.uniform(0.14, 0.2)
        parts.append(
            _limb(
                0.4 * radii.min() * direction,
                [direction, bend @ direction],
                [0.5 * radii.max() + 0.5 * length, 0.5 * length],
                radius * np.array([1.0, 0.95, 0.85]),
            )
        )
    function = _figure(parts, bodies, rng.uniform(0.1, 0.18))
    return _Implicit(_with_noise(rng, function), _bounds(parts, bodies), 0.12)


#: name: (builder, genus, one-line description), in the collection's order.
_FAMILIES: dict[str, tuple[Callable[[np.random.Generator], _Implicit], int, str]] = {
    "torus": (partial(_tori, count=1), 1, "a ring torus, slightly elliptical, genus 1"),
    "double_torus": (partial(_tori, count=2), 2, "two overlapping rings, genus 2"),
    "triple_torus": (partial(_tori, count=3), 3, "three rings in a bent chain, genus 3"),
    "ellipsoid": (_ellipsoid_family, 0, "an ellipsoid with three different semi-axes"),
    "blob": (_blob, 0, "a lumpy blob: a sphere with five to eight blended lumps"),
    "capsule": (_capsule_family, 0, "an elongated, slightly bent and tapered capsule"),
    "cup": (_cup, 1, "a cup with a handle (open cavity, thick wall), genus 1"),
    "one_protrusion": (
        partial(_protrusions, count=1),
        0,
        "an ellipsoidal body with one finger-like protrusion",
    ),
    "two_protrusions": (
        partial(_protrusions, count=2),
        0,
        "an ellipsoidal body with two protrusions",
    ),
    "biped": (_biped, 0, "a standing figure: torso, head, two arms and two legs, posed"),
    "quadruped": (_quadruped, 0, "a four-legged animal with neck, head and tail, posed"),
    "starfish": (_starfish, 0, "a flat body with five curling tapered arms"),
}


# --- meshing ---------------------------------------------------------------------------------


def _grid(axes: Sequence[np.ndarray]) -> np.ndarray:
    x, y, z = np.meshgrid(*axes, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


def _marching_cubes(values: np.ndarray, spacing, origin) -> tuple[np.ndarray, np.ndarray]:
    from skimage.measure import marching_cubes

    # With f < 0 inside, 'descent' winds the faces counter-clockwise seen from outside (measured:
    # the signed volume is positive; scikit-image's description of the option reads otherwise).
    vertices, faces, _, _ = marching_cubes(
        values, 0.0, spacing=tuple(float(s) for s in spacing), gradient_direction="descent"
    )
    return vertices.astype(np.float64) + origin, faces.astype(np.int64)


def _sample(world, origin, spacing, counts, slope: float) -> np.ndarray:
    """`world` on the grid ``origin + spacing * index``, exact near the surface only.

    Exact on every `_STRIDE`-th node; elsewhere the trilinear interpolant of those, replaced by
    the exact value where it is below ``2 slope H`` in magnitude (H the coarse spacing): the
    interpolant of a function of slope at most `slope` errs by at most ``sqrt(3) slope H``, so
    every other node keeps the sign of `world`, which is all marching cubes reads there.
    """
    counts = _STRIDE * (-(-(np.asarray(counts) - 1) // _STRIDE)) + 1
    axes = [origin[i] + spacing[i] * np.arange(counts[i]) for i in range(3)]
    coarse_axes = [a[::_STRIDE] for a in axes]
    values = world(_grid(coarse_axes)).reshape([a.size for a in coarse_axes])
    # Trilinear interpolation as three linear upsamplings, one axis at a time.
    t = np.arange(counts.max()) / _STRIDE
    for axis in range(3):
        below = np.minimum(t[: counts[axis]].astype(int), values.shape[axis] - 2)
        weight = (t[: counts[axis]] - below).reshape([-1 if d == axis else 1 for d in range(3)])
        values = (1.0 - weight) * np.take(values, below, axis=axis) + weight * np.take(
            values, below + 1, axis=axis
        )
    near = np.nonzero(np.abs(values) < 2.0 * slope * _STRIDE * spacing.max())
    values[near] = world(np.column_stack([origin[i] + spacing[i] * near[i] for i in range(3)]))
    return values


def _tessellate(shape: _Implicit, genus: int, target: float, rng: np.random.Generator, name: str):
    """Mesh `shape` under a random rotation and scale on a randomly spaced and shifted grid.

    Returns the `Mesh`, or None when the result is not closed, manifold, one piece, free of
    `Mesh` warnings and of genus `genus`.
    """
    from scipy.spatial.transform import Rotation

    rotation = Rotation.random(random_state=rng).as_matrix()
    scale = rng.uniform(0.8, 1.25)

    def world(points):
        return shape.function(_dot_rows(points, rotation) / scale) * scale

    # Coarse pass over the bounding cube: where the shape is, and its area.
    # The cube has a margin of a quarter radius: more than the slope * cell that frames it below.
    radius = 1.25 * shape.radius * scale
    axis = np.linspace(-radius, radius, _COARSE)
    cell = axis[1] - axis[0]
    coarse = world(_grid([axis] * 3)).reshape((_COARSE,) * 3)
    # Every surface point is within sqrt(3)/2 cells of a node, so nodes valued below
    # slope * sqrt(3)/2 cells (f has slope at most `slope`) frame the shape.
    near = np.argwhere(coarse <= shape.slope * cell)
    if near.size == 0 or near.min() == 0 or near.max() == _COARSE - 1:
        raise RuntimeError(f"{name}: the shape leaves its bounding cube (a bug of its family)")
    low, high = axis[near.min(axis=0)] - cell, axis[near.max(axis=0)] + cell
    # The shell |f| < cell / 2 has volume area * cell (exactly for a tube of radius above
    # cell / 2, so thin limbs count, unlike in a coarse marching-cubes mesh of them).
    area = np.count_nonzero(np.abs(coarse) < 0.5 * cell) * cell**2

    # A plane crosses (|n_x| + |n_y| + |n_z|) / h^2 grid edges per unit area, 1.5 / h^2 on
    # average over orientations, and marching cubes puts one vertex on each crossed edge.
    spacing = min(np.sqrt(1.5 * area / target), shape.thinnest * scale / _CELLS_PER_RADIUS)
    spacing = spacing * rng.uniform(0.9, 1.1, 3)
    origin = low - rng.uniform(0.0, 1.0, 3) * spacing
    counts = np.ceil((high - origin) / spacing).astype(int) + 2
    values = _sample(world, origin, spacing, counts, shape.slope)
    if any(np.min(values[side]) <= 0 for side in _GRID_SIDES):
        return None
    # A node on (or near) the surface makes marching cubes emit coincident vertices and zero-area
    # (or needle) faces: values below a tenth of a cell are pushed to a tenth of a cell, same
    # sign. Signs, hence the topology, are unchanged; the surface moves by at most h / 10 there;
    # a vertex then sits at least ~h / 16 from a node, and no angle falls below a few degrees.
    eps = 0.1 * spacing.min()
    values = np.where(np.abs(values) < eps, np.copysign(eps, values), values)
    vertices, faces = _marching_cubes(values, spacing, origin)
    vertices, faces, _ = clean_mesh(vertices, faces)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            mesh = Mesh(vertices, faces, name=name)
    except MeshError:
        return None
    if caught or not mesh.is_closed or mesh.n_components != 1 or mesh.genus != genus:
        return None
    return mesh


# --- public API ------------------------------------------------------------------------------


def synthetic_classes() -> dict[str, str]:
    """The families of the synthetic collection, in order, with a one-line description each.

    Returns
    -------
    dict of str to str
        Class name to description. Genus: 1 for ``torus`` and ``cup``, 2 for ``double_torus``,
        3 for ``triple_torus``, 0 for the others.
    """
    return {name: description for name, (_, _, description) in _FAMILIES.items()}


def _check_class(class_name, argument: str) -> str:
    if not isinstance(class_name, str) or class_name not in _FAMILIES:
        raise MeshError(
            f"{argument}: unknown synthetic class {class_name!r}; choose from "
            f"{', '.join(_FAMILIES)} (see synthetic_classes())"
        )
    return class_name


def _is_int(value) -> bool:
    """An integer, Python's or NumPy's, but not a bool."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _check_count(value, argument: str, minimum: int) -> int:
    """`value` as a Python int >= `minimum`, or a MeshError naming the argument."""
    if not _is_int(value) or int(value) < minimum:
        shown = int(value) if _is_int(value) else repr(value)
        raise MeshError(f"{argument}: expected an int >= {minimum}, got {shown}")
    return int(value)


def _check_seed(random_state, argument: str = "random_state") -> int:
    if random_state is None:
        return int(np.random.SeedSequence().generate_state(1, np.uint64)[0] >> np.uint64(1))
    if isinstance(random_state, np.random.Generator):
        return int(random_state.integers(0, 2**63 - 1))
    if not _is_int(random_state):
        raise MeshError(
            f"{argument}: expected a non-negative int, None or a numpy Generator, got "
            f"{random_state!r}"
        )
    random_state = int(random_state)
    if random_state < 0:
        raise MeshError(f"{argument}: must be >= 0, got {random_state}")
    return random_state


def _check_resolution(resolution) -> int:
    if not _is_int(resolution):
        raise MeshError(f"resolution: expected an int (vertices per model), got {resolution!r}")
    resolution = int(resolution)
    if resolution < _MIN_RESOLUTION:
        raise MeshError(
            f"resolution: must be >= {_MIN_RESOLUTION} vertices per model (thinner grids lose "
            f"the limbs and handles), got {resolution}"
        )
    if resolution > MAX_RESOLUTION:
        raise MeshError(
            f"resolution: must be <= {MAX_RESOLUTION} vertices per model (the sampling grid "
            f"grows as resolution**1.5 and would not fit in memory), got {resolution}"
        )
    return resolution


def _build(class_name: str, seed: int, index: int, resolution: int) -> Mesh:
    builder, genus, _ = _FAMILIES[class_name]
    sequence = np.random.SeedSequence([seed, zlib.crc32(class_name.encode()), index])
    rng = np.random.default_rng(sequence)
    name = f"{class_name}_{index:03d}"
    target = resolution * rng.uniform(*_TARGET_SPREAD)
    for attempt in range(_ATTEMPTS):
        shape = builder(rng)
        mesh = _tessellate(shape, genus, target * 1.1**attempt, rng, name)
        if mesh is not None:
            return mesh
    raise RuntimeError(
        f"{name} (seed {seed}): no valid mesh of genus {genus} in {_ATTEMPTS} attempts "
        "(a bug of the family)"
    )


def synthetic_shape(
    class_name: str,
    random_state: int | np.random.Generator | None = 0,
    *,
    index: int = 0,
    resolution: int = 2000,
) -> Mesh:
    """One model of the synthetic collection.

    Parameters
    ----------
    class_name : str
        A family of `synthetic_classes`.
    random_state : int, numpy Generator or None
        Seed. ``synthetic_shape(c, s, index=i)`` is the ``i``-th model of class ``c`` in
        ``synthetic_collection(random_state=s)`` (same resolution), byte for byte.
    index : int
        Which model of the class.
    resolution : int
        Mean target number of vertices (500 to `MAX_RESOLUTION`); each model's target is drawn in
        [0.65, 1.35] times it, and thin families (limbs, handles) get finer grids so that every
        tube is resolved.

    Returns
    -------
    Mesh
        Closed, manifold, one component, of the family's genus, consistently oriented with
        outward normals; named ``<class_name>_<index:03d>``.

    Raises
    ------
    MeshError
        Unknown class, negative seed or index, resolution outside 500..`MAX_RESOLUTION`.
    RuntimeError
        No valid mesh in 6 draws (a bug of the family; about 1 figure in 100 needs a second).
    """
    _check_class(class_name, "class_name")
    index = _check_count(index, "index", 0)
    return _build(class_name, _check_seed(random_state), index, _check_resolution(resolution))


@dataclass(frozen=True, eq=False)
class SyntheticCollection:
    """A classified collection of meshes.

    Attributes
    ----------
    meshes : tuple of Mesh
        The models, class by class.
    labels : ndarray of int, shape (n_models,)
        Index of each model's class in `class_names`.
    class_names : tuple of str
        The classes, in order.
    random_state : int
        The seed that rebuilds the collection.
    resolution : int
        The mean target number of vertices per model.
    """

    meshes: tuple[Mesh, ...]
    labels: np.ndarray
    class_names: tuple[str, ...]
    random_state: int
    resolution: int

    def __len__(self) -> int:
        return len(self.meshes)

    @property
    def model_ids(self) -> tuple[str, ...]:
        """``<class_name>_<index:03d>`` of each model, unique: the mesh names."""
        return tuple(mesh.name for mesh in self.meshes)

    @property
    def model_classes(self) -> tuple[str, ...]:
        """The class name of each model."""
        return tuple(self.class_names[i] for i in self.labels)


def synthetic_collection(
    n_per_class: int = 10,
    random_state: int | np.random.Generator | None = 0,
    *,
    classes: Sequence[str] | None = None,
    resolution: int = 2000,
) -> SyntheticCollection:
    """Build the synthetic collection: `n_per_class` models of each class.

    Parameters
    ----------
    n_per_class : int
        Models per class (at least 1): the classes are balanced.
    random_state : int, numpy Generator or None
        Seed; the same seed gives byte-identical meshes in any process. None draws one (kept in
        the result's `random_state`).
    classes : sequence of str, optional
        Which families of `synthetic_classes`, in this order; all by default. A model does not
        depend on which other classes are built.
    resolution : int
        Mean target number of vertices per model (see `synthetic_shape`).

    Returns
    -------
    SyntheticCollection

    Raises
    ------
    MeshError
        Unknown or repeated class names, an empty class list, ``n_per_class < 1``, a negative
        seed, resolution outside 500..`MAX_RESOLUTION`, or more than `MAX_COLLECTION_VERTICES`
        vertices in all.
    """
    n_per_class = _check_count(n_per_class, "n_per_class", 1)
    if classes is None:
        classes = tuple(_FAMILIES)
    elif isinstance(classes, str):
        raise MeshError(f"classes: expected a sequence of class names, got the string {classes!r}")
    classes = tuple(_check_class(c, "classes") for c in classes)
    if not classes:
        raise MeshError("classes: empty; pass None for all classes or a list of class names")
    if len(set(classes)) != len(classes):
        repeated = sorted({c for c in classes if classes.count(c) > 1})
        raise MeshError(f"classes: each class may appear once, repeated: {repeated}")
    seed = _check_seed(random_state)
    resolution = _check_resolution(resolution)
    total = n_per_class * len(classes) * resolution
    if total > MAX_COLLECTION_VERTICES:
        raise MeshError(
            f"n_per_class: {n_per_class} models of {len(classes)} classes at resolution "
            f"{resolution} make about {total} vertices (limit {MAX_COLLECTION_VERTICES}); ask "
            "for fewer models or a lower resolution"
        )
    meshes = tuple(_build(c, seed, i, resolution) for c in classes for i in range(n_per_class))
    labels = np.repeat(np.arange(len(classes)), n_per_class)
    labels.setflags(write=False)
    return SyntheticCollection(
        meshes=meshes,
        labels=labels,
        class_names=classes,
        random_state=seed,
        resolution=resolution,
    )


def write_collection(
    collection: SyntheticCollection, folder: str | os.PathLike, *, file_format: str = "off"
) -> Path:
    """Write a collection in the layout of the real data sets.

    ``<folder>/meshes/<model_id>.<file_format>`` for each model and ``<folder>/labels.csv`` with
    columns ``model_id,file,class_name`` (``file`` relative to the CSV), as
    ``datasets_scripts/`` write, so that the retrieval tools can be pointed at it. Existing files
    of the same names are overwritten.

    Parameters
    ----------
    collection : SyntheticCollection
    folder : str or os.PathLike
        Created if missing.
    file_format : {"off", "ply"}
        OFF (text with 10 decimals, as the SHREC sets) or binary PLY (trimesh writes float32
        coordinates: exact to a relative 2**-24).

    Returns
    -------
    Path
        The ``labels.csv`` file.

    Raises
    ------
    MeshError
        `collection` is not a SyntheticCollection, an unknown `file_format`, or a `folder` that
        is not a path or cannot be written.
    """
    if not isinstance(collection, SyntheticCollection):
        raise MeshError(
            f"collection: expected a SyntheticCollection (from synthetic_collection), got "
            f"{type(collection).__name__}"
        )
    if not isinstance(file_format, str) or file_format not in ("off", "ply"):
        raise MeshError(f"file_format: expected 'off' or 'ply', got {file_format!r}")
    try:
        folder = Path(os.fspath(folder))
    except TypeError:
        raise MeshError(
            f"folder: expected a str or os.PathLike naming a folder, got {type(folder).__name__}"
        ) from None
    rows = []
    try:
        (folder / "meshes").mkdir(parents=True, exist_ok=True)
        for mesh, model_id, class_name in zip(
            collection.meshes, collection.model_ids, collection.model_classes, strict=True
        ):
            relative = f"meshes/{model_id}.{file_format}"
            mesh.to_trimesh().export(folder / relative, file_type=file_format)
            rows.append((model_id, relative, class_name))
        labels = folder / "labels.csv"
        with labels.open("w", newline="") as handle:
            writer = csv.writer(handle, lineterminator="\n")
            writer.writerow(("model_id", "file", "class_name"))
            writer.writerows(rows)
    except OSError as exc:
        raise MeshError(
            f"folder: cannot write the collection into {str(folder)!r} ({exc.strerror or exc}); "
            "choose a writable folder"
        ) from None
    return labels
