"""The retrieval package's output files: `nodalgraph.output` raising `RetrievalError`.

The same two steps as every writer of nodalgraph (check the path before any work, then write it
whole or not at all), with the package's own exception: a bad output path given to a function of
`retrieval` raises `RetrievalError` (with `nodalgraph.output`'s message, which names the argument
and what to change), as every other bad input of the package does.
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import AbstractContextManager
from pathlib import Path

from nodalgraph import output

from .errors import RetrievalError

__all__ = ["output_path", "written_atomically"]


def output_path(path, suffixes: Sequence[str], where: str, *, argument: str = "path") -> Path:
    """`nodalgraph.output.output_path` raising `RetrievalError`."""
    return output.output_path(path, suffixes, where, argument=argument, error=RetrievalError)


def written_atomically(path: Path, where: str) -> AbstractContextManager[Path]:
    """`nodalgraph.output.written_atomically` raising `RetrievalError`."""
    return output.written_atomically(path, where, error=RetrievalError)
