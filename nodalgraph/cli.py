"""What the three commands (``nodalgraph-demo``, ``-validation``, ``-studies``) share.

One convention for how a command ends, after argparse's:

=====================================================  ======  ==================================
what happened                                          exit    on stderr
=====================================================  ======  ==================================
the work was done                                      0       nothing
a bad argument, or an `ng.NodalGraphError` the         2       one line: ``prog: error: ...``
library raised for the arguments given
the work ran but some of it failed (`RunFailed`)       1       one line: ``prog: error: ...``
interrupted (Ctrl-C)                                   130     one line: ``prog: interrupted``
=====================================================  ======  ==================================

Any other exception is a bug of nodalgraph and keeps its traceback.

Output folders are written whole or not at all: `StagedFolder` writes into a fresh hidden folder
beside ``--out`` and moves its files into place only when the work is done, so a failure or
Ctrl-C leaves nothing behind, and nothing is written before every argument has been checked.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import os
import secrets
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

from .errors import NodalGraphError

EXIT_FAILED = 1
EXIT_USAGE = 2
#: 128 + SIGINT, what a shell reports for a command stopped by Ctrl-C.
EXIT_INTERRUPTED = 130


class UsageError(Exception):
    """A bad command-line argument: one line on stderr, exit status 2."""


class RunFailed(Exception):
    """The work ran, and what it wrote was kept, but part of it failed: exit status 1."""


class Parser(argparse.ArgumentParser):
    """An `argparse.ArgumentParser` whose errors are `UsageError` (one line, no usage block)."""

    def error(self, message: str):
        raise UsageError(f"{message} (see {self.prog} --help)")


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def command(prog: str) -> Callable:
    """Decorate ``body(argv) -> int`` into a ``main(argv=None) -> int`` with the exit convention.

    Parameters
    ----------
    prog : str
        The command's name, the first word of each error line.

    Returns
    -------
    callable
        The decorator.
    """

    def decorate(body: Callable[[list[str] | None], int]) -> Callable[..., int]:
        @functools.wraps(body)
        def main(argv: list[str] | None = None) -> int:
            try:
                return body(argv)
            except (UsageError, NodalGraphError) as exc:
                status, message = EXIT_USAGE, f"error: {exc}"
            except RunFailed as exc:
                status, message = EXIT_FAILED, f"error: {exc}"
            except KeyboardInterrupt:
                status, message = EXIT_INTERRUPTED, "interrupted"
            print(f"{prog}: {_one_line(message)}", file=sys.stderr, flush=True)
            return status

        return main

    return decorate


def int_at_least(minimum: int, maximum: int | None = None) -> Callable[[str], int]:
    """An argparse ``type=`` for an integer in ``[minimum, maximum]``.

    Parameters
    ----------
    minimum : int
    maximum : int, optional
        No upper bound when None.

    Returns
    -------
    callable
        str -> int, raising `argparse.ArgumentTypeError` with the bounds.
    """

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum or (maximum is not None and value > maximum):
            bounds = f">= {minimum}" if maximum is None else f"in {minimum}..{maximum}"
            raise argparse.ArgumentTypeError(f"must be an integer {bounds}, got {value}")
        return value

    return parse


def folder_path(text: str) -> Path:
    """An argparse ``type=`` for a folder to write into: its shape is checked, nothing written.

    Refused: the empty string; an existing file; a path under a file; a path the system cannot
    hold (a name longer than the file system allows). Whether the folder can really be written
    is found out by `StagedFolder` (or `writable_folder`) once every argument has been checked.

    Parameters
    ----------
    text : str

    Returns
    -------
    Path
    """
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a folder, got an empty string")
    path = Path(text)
    try:
        if path.exists() and not path.is_dir():
            raise argparse.ArgumentTypeError(f"{text} is a file, not a folder")
        base = _existing_ancestor(path)
        if not base.is_dir():
            raise argparse.ArgumentTypeError(f"cannot make {text}: {base} is a file, not a folder")
        longest = os.pathconf(base, "PC_NAME_MAX")
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"cannot use {text}: {exc.strerror}") from None
    missing = Path(os.path.abspath(path)).relative_to(base).parts
    too_long = [name for name in missing if len(os.fsencode(name)) > longest]
    if too_long:
        raise argparse.ArgumentTypeError(
            f"cannot make {text}: the name {too_long[0][:40]}... is longer than the {longest} "
            "bytes a file name may have there"
        )
    return path


def _existing_ancestor(path: Path) -> Path:
    """The nearest of `path` and its parents that exists (the folder a new one is made in)."""
    absolute = Path(os.path.abspath(path))
    for candidate in (absolute, *absolute.parents):
        if candidate.exists():
            return candidate
    return Path(absolute.anchor)


def writable_folder(path: Path, option: str) -> Path:
    """Make `path` (and its parents) if missing, and check that a file can be made in it.

    For folders a command keeps between runs (a cache), which are not staged.

    Parameters
    ----------
    path : Path
    option : str
        The command-line option, for the error.

    Returns
    -------
    Path

    Raises
    ------
    UsageError
        The folder cannot be made or written.
    """
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".nodalgraph-probe-{secrets.token_hex(4)}"
        probe.mkdir()
        probe.rmdir()
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot write there ({exc.strerror})") from None
    return path


class StagedFolder:
    """A context manager: write into `path` as `path` stands, keep it only if the block succeeds.

    On entry a fresh hidden folder is made in the nearest existing folder of `path` (which tests
    that it can be written); the block writes there (`path` attribute). On a normal exit its files
    move into the output folder (made if missing; files of the same names are replaced, others
    are kept), each by a rename. On any exception, Ctrl-C included, it is deleted.

    Parameters
    ----------
    out : Path
        The output folder, as checked by `folder_path`.
    option : str
        The command-line option, for the error.

    Raises
    ------
    UsageError
        On entry: nothing can be written where `out` would be made.
    """

    def __init__(self, out: Path, option: str = "--out"):
        self.out = Path(os.path.abspath(out))
        self.option = option
        self.path: Path | None = None
        self._given = out

    def __enter__(self) -> StagedFolder:
        base = _existing_ancestor(self.out)
        self.path = base / f".{self.out.name or 'out'}.partial-{secrets.token_hex(4)}"
        try:
            self.path.mkdir()
            return self
        except OSError as exc:
            raise UsageError(
                f"{self.option} {self._given}: cannot write into {base} ({exc.strerror})"
            ) from None
        except BaseException:
            # Ctrl-C between making the folder and entering the block: __exit__ will not run.
            shutil.rmtree(self.path, ignore_errors=True)
            raise

    def final(self, staged: str | os.PathLike) -> Path:
        """Where a file written at `staged` (inside `path`) ends up, in the output folder."""
        return self.out / Path(staged).resolve().relative_to(self.path.resolve())

    def __exit__(self, kind, value, traceback) -> bool:
        try:
            if kind is None:
                self._commit()
        finally:
            shutil.rmtree(self.path, ignore_errors=True)
        return False

    def _commit(self) -> None:
        if self.out.exists():
            _merge(self.path, self.out)
            return
        made = [folder for folder in self.out.parents if not folder.exists()]
        try:
            self.out.parent.mkdir(parents=True, exist_ok=True)
            os.replace(self.path, self.out)
        except OSError as exc:
            for folder in made:  # deepest first
                with contextlib.suppress(OSError):
                    folder.rmdir()
            raise UsageError(
                f"{self.option} {self._given}: cannot make it ({exc.strerror}); nothing was kept"
            ) from None


def _merge(source: Path, target: Path) -> None:
    for entry in sorted(source.iterdir()):
        destination = target / entry.name
        if entry.is_dir() and destination.is_dir():
            _merge(entry, destination)
        else:
            os.replace(entry, destination)
