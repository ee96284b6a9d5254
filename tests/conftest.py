"""Shared fixtures: where the real data lives, and skipping (or failing) without it."""

from __future__ import annotations

import collections
import os
import sqlite3
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, settings

import nodalgraph as ng


def _shared_root() -> Path:
    """NODALGRAPH_SHARED, else ../shared beside the checkout, else /work/shared."""
    if "NODALGRAPH_SHARED" in os.environ:
        return Path(os.environ["NODALGRAPH_SHARED"])
    beside = Path(__file__).resolve().parents[2] / "shared"
    return beside if beside.exists() else Path("/work/shared")


# Property-based tests: a small budget by default (CI), a larger one for local audits with
# HYPOTHESIS_PROFILE=thorough. Deadlines are off: a timing is not a property.
settings.register_profile(
    "ci",
    max_examples=25,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.register_profile(
    "thorough",
    max_examples=1000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

DATA = _shared_root() / "data"
# The studies, the notebooks (their kernels inherit the environment) and the command lines find
# the data through this variable: one answer for the whole suite.
os.environ.setdefault("NODALGRAPH_SHARED", str(_shared_root()))


def pytest_collection_modifyitems(items):
    """The files with the most tests marked slow first, each file's tests in their order.

    Under ``-n auto --dist loadfile`` a file is one unit of work, handed out in this order
    (pyproject turns off pytest-xdist's own order, by number of tests, which put the long files
    with few tests, the notebooks and the command lines, last): the long files start first and
    the short ones fill in at the end, instead of one long file running alone at the end.
    """
    slow = collections.Counter(item.path for item in items if item.get_closest_marker("slow"))
    items.sort(key=lambda item: -slow[item.path])


def shared_path(*parts: str) -> Path:
    """A path under ../shared/data/; skips the test when absent, fails under REQUIRE_SHARED=1."""
    path = DATA.joinpath(*parts)
    if not path.exists():
        if os.environ.get("NODALGRAPH_REQUIRE_SHARED") == "1":
            pytest.fail(f"shared data required but missing: {path}")
        pytest.skip(f"shared data not present: {path}")
    return path


@pytest.fixture
def shared():
    return shared_path


@pytest.fixture(scope="session")
def closed_model_spectrum():
    """``get(file_name)``: the linear FEM spectrum (k = 50) of a model of models/closed/.

    Solved once a session: the graph and critical-point tests check different properties of
    the same eigenfunctions (a Spectrum is a frozen value with read-only arrays).
    """
    cache = {}

    def get(name: str) -> ng.Spectrum:
        if name not in cache:
            mesh = ng.load_mesh(shared_path("models", "closed", name))
            cache[name] = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), 50)
        return cache[name]

    return get


def bumpy_sphere():
    """A closed irregular mesh: icosphere(2) with radial noise (no symmetry left)."""
    sphere = ng.icosphere(2)
    rng = np.random.default_rng(11)
    radii = 1.0 + 0.05 * rng.standard_normal((sphere.n_vertices, 1))
    return ng.Mesh(sphere.vertices * radii, sphere.faces, name="bumpy sphere")


def one_norm(matrix) -> float:
    """The 1-norm (largest column sum of magnitudes) of a sparse matrix."""
    return float(abs(matrix).sum(axis=0).max())


def eigen_tolerance(op) -> float:
    """Absolute accuracy of dense eigenvalues of (A, B) for diagonal B: n eps ||B^-1 A||_1."""
    scaled = sp.diags(1.0 / op.mass.diagonal()) @ op.stiffness
    return op.n_dofs * np.finfo(float).eps * one_norm(scaled)


# ----------------------------------------------------------------------------------------------
# Retrieval

#: The tables of a retrieval index file (`retrieval.index`).
INDEX_TABLES = ("meta", "models", "parameter_sets", "descriptors", "failures")


def index_content(path: Path) -> dict:
    """Every row of every table of a retrieval index file, as SQLite holds them."""
    connection = sqlite3.connect(path)
    try:
        return {
            table: connection.execute(f"SELECT * FROM {table} ORDER BY 1, 2").fetchall()
            for table in INDEX_TABLES
        }
    finally:
        connection.close()


@pytest.fixture(scope="session")
def small_collection(tmp_path_factory) -> Path:
    """Six models of three classes in the datasets layout; returns the labels.csv.

    Shared by the retrieval tests: copy it (its folder, ``labels.parent``) before changing it.
    """
    folder = tmp_path_factory.mktemp("small_collection")
    meshes = ng.synthetic_collection(2, classes=["torus", "ellipsoid", "capsule"], resolution=600)
    return ng.write_collection(meshes, folder)
