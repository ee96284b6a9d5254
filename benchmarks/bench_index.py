"""The retrieval index: build it locally or on a Dask cluster, and compare two index files.

One command each (BLAS on one thread, as in the other benchmarks; run them one at a time)::

    # build an index on this machine, in N processes; wall time, the machine's load
    python benchmarks/bench_index.py local SOURCE INDEX [--jobs 2] [--kinds fusion]

    # build it on a Dask cluster: the scheduler at ADDRESS, or (without --scheduler) a
    # scheduler and `--workers N` worker processes of one thread each started on this machine
    # with the `dask` command for the run and stopped after it
    python benchmarks/bench_index.py cluster SOURCE INDEX [--scheduler tcp://HOST:8786]
        [--workers 2] [--kinds fusion]

    # are two index files the same, table by table and row by row (descriptor blobs, models,
    # failures with their messages, parameter sets, meta)?
    python benchmarks/bench_index.py compare A.sqlite B.sqlite

    # CPU seconds of one index task (describing a mesh) in a process-pool worker, in a Dask
    # worker as Dask starts it, and in one without Dask's MALLOC_TRIM_THRESHOLD_, mesh by mesh;
    # then the CPU an idle Dask worker process spends
    python benchmarks/bench_index.py task-cpu MESH [MESH ...]

`local` and `cluster` refuse an INDEX that exists, so that each times a whole first run.
Figures and the commands that made them: `benchmarks/README.md`, "Index on a cluster".
"""

from __future__ import annotations

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import resource  # noqa: E402
import socket  # noqa: E402
import sqlite3  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

TABLES = ("meta", "models", "parameter_sets", "descriptors", "failures")


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"{one:.2f} {five:.2f} {fifteen:.2f}"


def _cpu_seconds() -> float:
    """CPU time (user + system) of this process and of every process it started and waited
    for: the pool's workers, or the scheduler and the workers of a cluster started here."""
    return sum(
        usage.ru_utime + usage.ru_stime
        for usage in map(resource.getrusage, (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    )


def _fresh(index: str) -> Path:
    path = Path(index)
    if path.exists():
        sys.exit(f"bench_index: {index} exists; give a new file, so that the run is a whole one")
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _build(source: str, index: Path, kinds: list, **options) -> None:
    import retrieval

    print(f"load average before (1, 5, 15 min): {_load()}", flush=True)
    started = time.perf_counter()
    summary = retrieval.build_index(source, index, tuple(kinds), progress=False, **options)
    seconds = time.perf_counter() - started
    print(summary)
    print(f"wall time: {seconds:.1f} s")
    print(f"load average after (1, 5, 15 min): {_load()}")


def local(arguments) -> None:
    index = _fresh(arguments.index)
    print(f"local run: jobs={arguments.jobs}, kinds={arguments.kinds}")
    cpu = _cpu_seconds()
    _build(arguments.source, index, arguments.kinds, jobs=arguments.jobs)
    print(f"CPU time, this process and its workers: {_cpu_seconds() - cpu:.1f} s")


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _wait_for_workers(address: str, workers: int, timeout: float = 300) -> None:
    import distributed

    with distributed.Client(address, set_as_default=False) as client:
        client.wait_for_workers(workers, timeout=timeout)


def cluster(arguments) -> None:
    index = _fresh(arguments.index)
    if arguments.scheduler is not None:
        print(f"cluster run on {arguments.scheduler}, kinds={arguments.kinds}")
        _build(arguments.source, index, arguments.kinds, scheduler=arguments.scheduler)
        return
    cpu = _cpu_seconds()
    address = f"tcp://127.0.0.1:{_free_port()}"
    dask = [sys.executable, "-m", "dask"]  # the `dask` command of this Python
    logs = index.with_suffix(".dask.log").open("w")
    started = time.perf_counter()
    processes = [
        subprocess.Popen(
            [
                *dask,
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                address.rsplit(":", 1)[1],
                "--no-dashboard",
            ],
            stdout=logs,
            stderr=subprocess.STDOUT,
        )
    ]
    try:
        time.sleep(1.0)
        processes.append(
            subprocess.Popen(
                [
                    *dask,
                    "worker",
                    address,
                    "--nworkers",
                    str(arguments.workers),
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                ],
                stdout=logs,
                stderr=subprocess.STDOUT,
            )
        )
        _wait_for_workers(address, arguments.workers)
        print(
            f"cluster run: `dask scheduler` and `dask worker --nworkers {arguments.workers} "
            f"--nthreads 1` on this machine ({address}, up in "
            f"{time.perf_counter() - started:.1f} s), kinds={arguments.kinds}"
        )
        _build(arguments.source, index, arguments.kinds, scheduler=address)
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in reversed(processes):
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        logs.close()
    print(
        "CPU time, this process, the scheduler and the workers (their start included): "
        f"{_cpu_seconds() - cpu:.1f} s"
    )


def _rows(path: str) -> dict:
    connection = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        return {
            table: connection.execute(f"SELECT * FROM {table} ORDER BY 1, 2").fetchall()
            for table in TABLES
        }
    finally:
        connection.close()


def compare(arguments) -> None:
    first, second = _rows(arguments.a), _rows(arguments.b)
    print(f"| table | rows in {Path(arguments.a).name} | rows in {Path(arguments.b).name} | same |")
    print("|---|---:|---:|---|")
    same = True
    for table in TABLES:
        equal = first[table] == second[table]
        same &= equal
        print(
            f"| {table} | {len(first[table])} | {len(second[table])} | {'yes' if equal else 'NO'} |"
        )
        if not equal:
            for row_a, row_b in zip(first[table], second[table], strict=False):
                if row_a != row_b:
                    print(f"  first difference: {row_a[:2]!r} against {row_b[:2]!r}")
                    break
    print("identical" if same else "DIFFERENT")
    if not same:
        sys.exit(1)


def _task_cpu(file: str) -> tuple[float, float, float]:
    """Load and describe one mesh with the index's default kind (what an index task computes);
    (CPU s of the calling thread, CPU s of its whole process meanwhile, wall s)."""
    import nodalgraph as ng

    thread, process, wall = time.thread_time(), time.process_time(), time.perf_counter()
    ng.describe(ng.load_mesh(file), "fusion")
    return (
        time.thread_time() - thread,
        time.process_time() - process,
        time.perf_counter() - wall,
    )


#: Seconds over which `task-cpu` measures the CPU an idle Dask worker process spends.
IDLE_SECONDS = 20.0


def task_cpu(arguments) -> None:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from contextlib import ExitStack

    import dask
    import distributed

    files = [str(Path(file).resolve()) for file in arguments.meshes]
    with ExitStack() as stack:
        pool = stack.enter_context(
            ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
        )
        runners = {"process pool": lambda file: pool.submit(_task_cpu, file).result()}
        for name, config in (
            ("Dask worker", {}),
            ("Dask, no trim", {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}),
        ):
            with dask.config.set(config):  # read when the worker process is spawned
                cluster = stack.enter_context(
                    distributed.LocalCluster(
                        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0"
                    )
                )
            client = stack.enter_context(distributed.Client(cluster, set_as_default=False))
            runners[name] = lambda file, client=client: client.submit(
                _task_cpu, file, pure=False
            ).result()
        for run in runners.values():
            run(files[0])  # imports and caches, not timed
        # Mesh by mesh, the three in turn: the machine's load changes alike for each.
        columns = {name: [] for name in runners}
        for file in files:
            for name, run in runners.items():
                columns[name].append(run(file))
        print(f"load average (1, 5, 15 min): {_load()}")
        # Dask's standing cost: an idle worker process's CPU (heartbeats, event loop, memory
        # monitor, profiler), here the last client's.
        before = next(iter(client.run(time.process_time).values()))
        time.sleep(IDLE_SECONDS)
        idle = next(iter(client.run(time.process_time).values())) - before
    print(
        "CPU s of the task's thread / of its whole process meanwhile (wall s), mesh by mesh in "
        "turn:\n"
    )
    print("| mesh | " + " | ".join(columns) + " |")
    print("|---|" + "---:|" * len(columns))
    for row, file in enumerate(files):
        cells = ["{:.2f} / {:.2f} ({:.2f})".format(*columns[name][row]) for name in columns]
        print(f"| {Path(file).name} | " + " | ".join(cells) + " |")
    totals = [
        "{:.2f} / {:.2f} ({:.2f})".format(
            *(sum(values) for values in zip(*columns[name], strict=True))
        )
        for name in columns
    ]
    print("| total | " + " | ".join(totals) + " |")
    print(
        f"\nan idle Dask worker process: {idle:.2f} CPU s in {IDLE_SECONDS:.0f} s "
        f"({100 * idle / IDLE_SECONDS:.1f}% of a core)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    for name, function in (("local", local), ("cluster", cluster)):
        command = commands.add_parser(name)
        command.add_argument("source", help="a folder of meshes or a labels.csv")
        command.add_argument("index", help="the index file to create")
        command.add_argument("--kinds", nargs="+", default=["fusion"])
        command.set_defaults(function=function)
        if name == "local":
            command.add_argument("--jobs", type=int, default=2)
        else:
            command.add_argument("--scheduler", help="an existing scheduler's address")
            command.add_argument("--workers", type=int, default=2)
    command = commands.add_parser("compare")
    command.add_argument("a")
    command.add_argument("b")
    command.set_defaults(function=compare)
    command = commands.add_parser("task-cpu")
    command.add_argument("meshes", nargs="+", help="mesh files")
    command.set_defaults(function=task_cpu)
    arguments = parser.parse_args()
    arguments.function(arguments)


if __name__ == "__main__":
    main()
