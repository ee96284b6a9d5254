"""The retrieval index built on a Dask cluster (a `distributed.LocalCluster` of worker
processes): the same database as a local run, resumable, and clear errors for a scheduler that
cannot be reached, is lost, or runs workers of another nodalgraph version."""

from __future__ import annotations

import shutil
import socket
import sqlite3
import threading
import time
from pathlib import Path

import dask
import distributed
import pytest

import nodalgraph as ng
import retrieval
from tests.conftest import index_content

#: Small parameters, so that a model takes a fraction of a second.
KINDS = {"shape_dna": {"n_eigenvalues": 8}, "nodal_graph": {"k": 10, "bands": 3}}
BROKEN = "OFF\n3 1 0\n0 0 0\n1 0 0\n"


@pytest.fixture(scope="module")
def cluster():
    """Two worker processes of one thread each, as `dask worker --nworkers 2 --nthreads 1`."""
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as local:
        yield local


@pytest.fixture(scope="module")
def client(cluster):
    with distributed.Client(cluster, set_as_default=False) as connected:
        yield connected


@pytest.fixture(scope="module")
def collection(small_collection, tmp_path_factory) -> Path:
    """The six models of `small_collection` and a broken mesh, in the datasets layout: the
    labels.csv."""
    folder = tmp_path_factory.mktemp("collection")
    shutil.copytree(small_collection.parent, folder, dirs_exist_ok=True)
    labels = folder / small_collection.name
    (folder / "meshes" / "broken.off").write_text(BROKEN)
    with labels.open("a", newline="") as handle:
        handle.write("broken_000,meshes/broken.off,broken\n")
    return labels


@pytest.fixture(scope="module")
def reference(collection, tmp_path_factory) -> Path:
    """The index of a local run (this process, jobs=1)."""
    path = tmp_path_factory.mktemp("reference") / "index.sqlite"
    retrieval.build_index(collection, path, KINDS)
    return path


@pytest.mark.slow
def test_a_cluster_run_stores_exactly_what_a_local_run_stores(
    client, collection, reference, tmp_path
):
    path = tmp_path / "index.sqlite"
    summary = retrieval.build_index(collection, path, KINDS, scheduler=client)
    assert (summary.models, summary.computed, summary.failed, summary.skipped) == (7, 6, 1, 0)
    # Every table to the bit: descriptor blobs and headers, models with their counts, labels
    # and metadata, parameter sets, and the broken mesh's failures with their messages.
    assert index_content(path) == index_content(reference)
    broken = str(collection.parent / "meshes" / "broken.off")
    assert {(f.path, f.kind, f.error) for f in summary.failures} == {
        ("meshes/broken.off", kind, "MeshError") for kind in KINDS
    }
    # The workers read a copy of the bytes sent to them; the messages name the file itself.
    assert all(failure.message.startswith(f"{broken}:") for failure in summary.failures)
    again = retrieval.build_index(collection, path, KINDS, scheduler=client)
    assert (again.computed, again.failed, again.skipped) == (0, 0, 7)
    assert index_content(path) == index_content(reference)
    assert client.status == "running"  # a client given is left open


@pytest.mark.slow
def test_workers_of_another_nodalgraph_version_are_refused(client, collection, tmp_path):
    path = tmp_path / "index.sqlite"
    client.run(exec, "import nodalgraph; nodalgraph.__version__ = '0.0.0.other'", {})
    try:
        with pytest.raises(retrieval.RetrievalError, match="described by nodalgraph 0.0.0.other"):
            retrieval.build_index(collection, path, KINDS, scheduler=client)
    finally:
        client.run(exec, f"import nodalgraph; nodalgraph.__version__ = {ng.__version__!r}", {})
    assert index_content(path)["descriptors"] == [] and index_content(path)["failures"] == []


@pytest.mark.slow
def test_a_closed_client_is_refused(cluster, collection, tmp_path):
    closed = distributed.Client(cluster, set_as_default=False)
    closed.close()
    with pytest.raises(retrieval.RetrievalError, match="the distributed.Client given is closed"):
        retrieval.build_index(collection, tmp_path / "index.sqlite", KINDS, scheduler=closed)
    assert not (tmp_path / "index.sqlite").exists()


def unused_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_scheduler_errors_are_clear_and_write_nothing(collection, tmp_path):
    path = tmp_path / "index.sqlite"
    address = f"tcp://127.0.0.1:{unused_port()}"
    started = time.perf_counter()
    with dask.config.set({"distributed.comm.timeouts.connect": "0.5s"}):
        with pytest.raises(
            retrieval.RetrievalError,
            match=f"cannot reach the Dask scheduler at {address} .*start one with `dask scheduler`",
        ):
            retrieval.build_index(collection, path, KINDS, scheduler=address)
    # Dask's connect timeout is the wait: a configuration the caller controls.
    assert time.perf_counter() - started < 30
    for scheduler, jobs, message in (
        ("nope://host:1", 1, "'nope://host:1' is not a scheduler address"),
        ("", 1, "'' is not a scheduler address"),
        ("tcp://", 1, "'tcp://' is not a scheduler address"),
        ("http://x", 1, "'http://x' is not a scheduler address"),
        ("inproc://nope", 1, "'inproc://nope' is not a scheduler address"),
        (8786, 1, "scheduler: expected None, a Dask scheduler address"),
        (address, 2, "jobs: 2 with a scheduler"),
    ):
        with pytest.raises(retrieval.RetrievalError, match=message):
            retrieval.build_index(collection, path, KINDS, jobs=jobs, scheduler=scheduler)
    # No Client is made for a malformed address: one after another they are refused at once.
    assert time.perf_counter() - started < 30
    assert not path.exists()


@pytest.mark.slow
def test_a_lost_connection_stops_the_run_and_a_new_one_resumes_it(
    cluster, client, collection, reference, tmp_path
):
    """The connection to the scheduler closes just after the first model's commit (at most
    four of the seven tasks are out then): the run stops with one clear error, keeps what it
    committed, and the next run on the cluster completes the very database of a local run."""
    path = tmp_path / "index.sqlite"
    total = len(index_content(reference)["descriptors"])
    lost = distributed.Client(cluster, set_as_default=False)

    def close_after_the_first_commit():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not committed(path):
            time.sleep(0.005)
        lost.close()

    watcher = threading.Thread(target=close_after_the_first_commit)
    watcher.start()
    try:
        with pytest.raises(
            retrieval.RetrievalError,
            match=f"lost the Dask scheduler at {cluster.scheduler_address} .*run again to resume",
        ):
            retrieval.build_index(collection, path, KINDS, scheduler=lost)
    finally:
        watcher.join()
    assert 0 < committed(path) < total
    summary = retrieval.build_index(collection, path, KINDS, scheduler=client)
    assert 0 < summary.skipped < 7
    assert index_content(path) == index_content(reference)


def committed(path: Path) -> int:
    """Descriptor rows committed so far (0 before the file or its tables exist)."""
    if not path.exists():
        return 0
    connection = sqlite3.connect(path, timeout=10)
    try:
        return connection.execute("SELECT COUNT(*) FROM descriptors").fetchone()[0]
    except sqlite3.OperationalError:  # the tables are not there yet
        return 0
    finally:
        connection.close()
