"""The console script ``nodalgraph-retrieval``: `retrieval.cli.main`, with Ctrl-C handled from
the first instant.

`retrieval.cli.main` ends a Ctrl-C with exit status 130 and one line on standard error (the
convention of `nodalgraph.cli`), but only once it runs; before, Python spends a second or more
importing the command (nodalgraph, NumPy, SciPy, trimesh, ...), and a Ctrl-C then printed a
traceback. Any module of the ``retrieval`` package imports all that first (its ``__init__``), so
the console script is this module, outside the package, which imports nothing but ``sys`` and
imports the command inside `main`, under the same convention. Out of any script's reach: Python's
own start (its ``site`` module, the first few tens of milliseconds), and ``python -m retrieval``,
which imports the package before anything of its own runs.
"""

from __future__ import annotations

import sys

__all__ = ["PROG", "main"]

#: `retrieval.cli.PROG`, which cannot be imported before the guard.
PROG = "nodalgraph-retrieval"

#: `nodalgraph.cli.EXIT_INTERRUPTED` (128 + SIGINT).
EXIT_INTERRUPTED = 130


def main(argv: list[str] | None = None) -> int:
    """Import `retrieval.cli` and run its `main`; exit status 130 on a Ctrl-C during the import.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status of `retrieval.cli.main`, or 130 (with ``nodalgraph-retrieval:
        interrupted`` on standard error) when interrupted while importing it.
    """
    try:
        from retrieval.cli import main as command
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
    return command(argv)
