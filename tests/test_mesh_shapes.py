"""Built-in shapes: sizes checked before anything is built, integer arguments of every kind."""

from __future__ import annotations

import numpy as np
import pytest

import nodalgraph as ng
from nodalgraph.shapes import MAX_FACES


@pytest.mark.parametrize("subdivisions", [10, 12, 40, 2**62])
def test_icosphere_refuses_absurd_sizes_at_once(subdivisions):
    with pytest.raises(ng.MeshError, match=r"faces, above the limit of 10,000,000 .* <= 9"):
        ng.icosphere(subdivisions)


def test_the_largest_allowed_icosphere_is_within_the_limit():
    assert 20 * 4**9 <= MAX_FACES < 20 * 4**10


@pytest.mark.parametrize(("nx", "ny"), [(10**4, 10**4), (2, 10**7), (10**12, 1)])
def test_rectangle_refuses_absurd_sizes_at_once(nx, ny):
    with pytest.raises(ng.MeshError, match=rf"nx={nx}, ny={ny} would make [\d,]+ faces"):
        ng.rectangle(nx=nx, ny=ny)


@pytest.mark.parametrize("kind", [np.int8, np.uint8, np.int16, np.uint32, np.int64, np.uint64])
def test_numpy_integers_are_accepted(kind):
    sphere = ng.icosphere(kind(1))
    assert sphere.n_faces == 80 and sphere.name == "icosphere(1)"
    grid = ng.rectangle(nx=kind(3), ny=kind(2))
    assert grid.n_faces == 12


@pytest.mark.parametrize("value", [True, np.bool_(False), 2.0, np.float64(1), "3", None])
def test_bools_floats_and_others_are_refused(value):
    with pytest.raises(ng.MeshError, match="subdivisions must be an integer >= 0"):
        ng.icosphere(value)
    with pytest.raises(ng.MeshError, match="nx must be an integer >= 1"):
        ng.rectangle(nx=value)


@pytest.mark.parametrize("radius", [1e-300, 1e-141, 1e151, 1e300])
def test_lengths_outside_the_representable_range_are_named(radius):
    with pytest.raises(ng.MeshError, match=r"icosphere: radius must lie in \[1e-140, 1e\+150\]"):
        ng.icosphere(1, radius=radius)
    with pytest.raises(ng.MeshError, match=r"rectangle: b must lie in"):
        ng.rectangle(b=radius, nx=2, ny=2)


@pytest.mark.parametrize("radius", [1e-140, 1e150])
def test_the_ends_of_the_length_range_build_valid_meshes(radius):
    sphere = ng.icosphere(1, radius=radius)
    unit = ng.icosphere(1)
    assert np.allclose(sphere.face_areas / radius**2, unit.face_areas, rtol=1e-14)


@pytest.mark.parametrize("seed", ["x", 1.5, True, -1])
def test_rectangle_seed_must_be_an_integer(seed):
    with pytest.raises(ng.MeshError, match="random_state must be None or an integer >= 0"):
        ng.rectangle(jitter=0.1, random_state=seed)
