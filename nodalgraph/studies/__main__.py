"""``nodalgraph-studies --out DIR [--small]`` (or ``python -m nodalgraph.studies``): the studies.

Every figure of the nodal-domain studies, the benchmark table and ``results.json``, written into
DIR all at once when the studies have run (see `nodalgraph.cli` for the exit statuses).
"""

from __future__ import annotations

import os

from ..cli import (
    Parser,
    RunFailed,
    StagedFolder,
    UsageError,
    command,
    folder_path,
    writable_folder,
)
from ._data import data_root
from .figures import STUDIES, make_figures

PROG = "nodalgraph-studies"


def _studies(text: str) -> list[str]:
    names = [name.strip() for name in text.split(",")]
    unknown = [name for name in names if name not in STUDIES]
    if unknown:
        raise UsageError(
            f"argument --only: unknown studies {unknown}; give a comma-separated subset of "
            f"{','.join(STUDIES)}"
        )
    return list(dict.fromkeys(names))


def _failures(results) -> list[str]:
    """The models a study could not compute, as ``study: model (file): error`` lines."""
    return [str(failure) for failure in results.failures]


@command(PROG)
def main(argv: list[str] | None = None) -> int:
    """Run the studies; see ``nodalgraph-studies --help``.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 done, 1 some models failed (the files are written and list them),
        2 a bad argument (one line on stderr), 130 interrupted.
    """
    parser = Parser(
        prog=PROG,
        description="Run the nodal-domain studies (Reuter et al. 2009, Section 4) and write "
        "their figures (PNG), the benchmark table (Markdown) and results.json.",
    )
    parser.add_argument("--out", required=True, type=folder_path, help="output folder")
    parser.add_argument("--small", action="store_true", help="few small models: seconds")
    parser.add_argument(
        "--data", default=None, help="the shared data folder (default: found, see data_root)"
    )
    parser.add_argument(
        "--cache", type=folder_path, default=None, help="folder to cache spectra in, kept"
    )
    parser.add_argument(
        "--only",
        default=None,
        help=f"comma-separated subset of {','.join(STUDIES)}",
    )
    args = parser.parse_args(argv)
    only = _studies(args.only) if args.only is not None else None
    root = data_root(args.data)
    for variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(variable, "1")
    cache = writable_folder(args.cache, "--cache") if args.cache is not None else None
    with StagedFolder(args.out) as staged:
        results = make_figures(staged.path, small=args.small, data=root, cache_dir=cache, only=only)
        files = [staged.final(path) for path in results.files]
        summary = staged.path / "results.json"  # lists the files relative to the folder
    for path in files:
        print(path)
    if "psb" in results.tables:
        from .psb import format_psb_table

        print(format_psb_table(results.tables["psb"]))
    failures = _failures(results)
    if failures:
        raise RunFailed(
            f"{len(failures)} models failed (listed in {staged.final(summary)}), e.g. {failures[0]}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
