"""``nodalgraph-validation --out DIR`` (or ``python -m nodalgraph.validation``): Figures 1-4, table.

Writes, into DIR: ``figure1_curved_rectangle.png`` and ``figure2_eigenfunction_24.png`` (the 24th
Dirichlet eigenfunction of the curved rectangle), ``figure3_rectangle.png`` (jittered rectangle)
and ``figure4_sphere.png``, ``errors_<case>.png`` for every other mesh, ``table.md`` (the error
table and the rankings) and ``errors.csv`` (every error of every operator, for re-plotting); all
at once when the study has run (see `nodalgraph.cli` for the exit statuses).
"""

from __future__ import annotations

import csv
import warnings

from ..cli import Parser, RunFailed, StagedFolder, UsageError, command, folder_path, int_at_least
from ..errors import MeshError, MeshWarning, OperatorError
from ..operators import laplacian, operator_kinds
from .meshes import study_cases
from .study import (
    error_rows,
    markdown_table,
    plot_all_errors,
    plot_eigenfunction,
    ranking_rows,
    run_study,
)

PROG = "nodalgraph-validation"

#: Largest ``--vertices``: a hundred times the paper's meshes (the cubic FEM of a mesh this size
#: has about 900,000 DOFs); beyond it the study would run out of memory before it ends.
MAX_VERTICES = 100_000


def _fewest_dofs(cases, kinds) -> tuple[int, str, str]:
    """The smallest number of free DOFs over every operator of the study, and whose it is."""
    fewest = None
    for case in cases:
        for kind in kinds:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", MeshWarning)
                    n = laplacian(case.mesh, kind, boundary=case.boundary).free_dofs.size
            except OperatorError:
                continue  # not built there (Belkin on a mesh with boundary): the study skips it
            if fewest is None or n < fewest[0]:
                fewest = (n, kind, case.name)
    return fewest


@command(PROG)
def main(argv: list[str] | None = None) -> int:
    """Run the correctness study; see ``nodalgraph-validation --help``.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 done, 1 some operator failed to solve (the files are written and
        say which), 2 a bad argument (one line on stderr), 130 interrupted.
    """
    parser = Parser(
        prog=PROG,
        description="Reproduce the correctness study of Reuter et al. 2009, Section 3.",
    )
    parser.add_argument("--out", type=folder_path, default="validation", help="output folder")
    parser.add_argument(
        "--k", type=int_at_least(1), default=200, help="eigenfunctions per operator (200)"
    )
    parser.add_argument(
        "--vertices",
        type=int_at_least(1, MAX_VERTICES),
        default=1000,
        help=f"mesh size, at most {MAX_VERTICES} (1000)",
    )
    parser.add_argument(
        "--kinds", nargs="+", default=None, metavar="KIND", help="operator kinds (all)"
    )
    parser.add_argument("--boundary", default="neumann", choices=("neumann", "dirichlet"))
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    kinds = list(operator_kinds()) if args.kinds is None else list(dict.fromkeys(args.kinds))
    unknown = [kind for kind in kinds if kind not in operator_kinds()]
    if unknown:
        raise UsageError(
            f"argument --kinds: unknown operator kinds {unknown}; choose among "
            f"{', '.join(operator_kinds())}"
        )
    try:
        cases = study_cases(args.vertices, args.boundary)
    except MeshError as exc:
        raise UsageError(f"argument --vertices: {exc}") from None
    fewest = _fewest_dofs(cases, kinds)
    if fewest is None:
        raise UsageError(f"argument --kinds: none of {kinds} can be built on the study's meshes")
    if args.k > fewest[0]:
        n, kind, case = fewest
        raise UsageError(
            f"argument --k: {args.k} eigenpairs asked, but {kind} on the {case} has only {n} "
            f"free DOFs at --vertices {args.vertices}; ask for --k {n} or fewer, or more vertices"
        )
    with StagedFolder(args.out) as staged:
        out = staged.path
        study = run_study(cases, kinds, args.k, progress=not args.quiet)
        written = plot_eigenfunction(out, index=min(24, args.k), n_vertices=args.vertices)
        written += plot_all_errors(study, out)
        table = out / "table.md"
        table.write_text(
            f"# Correctness study (k = {study.k}, ~{args.vertices} vertices, {args.boundary})\n\n"
            "## Eigenfunction error (Reuter et al. 2009, Section 3), L2 of the mesh\n\n"
            + markdown_table(error_rows(study))
            + "\n## The paper's rankings\n\n"
            + markdown_table(ranking_rows(study))
        )
        with open(out / "errors.csv", "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["case", "operator", "refined", "index", "error", "eigenvalue_error"])
            for r in study.results:
                if r.score is None:
                    continue
                for i, (e, v) in enumerate(
                    zip(r.score.eigenfunction_errors, r.score.eigenvalue_errors, strict=True)
                ):
                    writer.writerow(
                        [r.case.name, r.kind, int(r.refined), i + 1, f"{e:.6e}", f"{v:.6e}"]
                    )
        written += [table, out / "errors.csv"]
    print("wrote", *(str(staged.final(p)) for p in written), sep="\n  ")
    # A run that failed (Study.failures); operators not built (Belkin on meshes with boundary)
    # are skipped by design.
    failed = [r for r in study.results if r.failed]
    if failed:
        first = failed[0]
        raise RunFailed(
            f"{len(failed)} of {len(study.results)} operator runs failed to solve (see "
            f"{staged.final(table)}), e.g. {first.label} on the {first.case.name}: {first.note}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
