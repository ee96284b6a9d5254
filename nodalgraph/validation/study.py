"""The correctness study of Reuter et al. 2009, Section 3: run it, tabulate it, draw it.

`run_study` computes the first k eigenpairs of every operator on every test mesh (and of the
linear, vertex-based operators on the mesh refined into 9 similar triangles per face, which has
the DOFs of cubic FEM on the coarse one) and scores them with `score`. The refinement keeps the
coarse geometry (its new vertices lie on the flat triangles, exactly at the P3 DOFs): on the
cylinder and the sphere the refined linear methods and cubic FEM then approximate the same
polyhedral surface, and the comparison isolates the discretisation from the geometry.
`error_rows` and `ranking_rows` make the closing table (medians and maxima of the error over
index ranges, and whether the paper's rankings held), `markdown_table` writes it, `plot_errors`
draws Figures 3 and 4, and `plot_eigenfunction` Figures 1 and 2.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..eigen import eigensolve
from ..errors import OperatorError
from ..operators import laplacian, operator_kinds
from ..refine import dof_mesh, subdivide
from ..studies.failures import Failure, attempt
from .error import Score, l2_mass, projection_errors, score
from .exact import ExactCylinder
from .meshes import Case, cylinder_mesh, study_cases

#: The index ranges of the table (1-based, inclusive), as in the issue.
RANGES = ((1, 50), (51, 100), (101, 200))

#: The paper's ranking on the rectangle, best first (Reuter et al. 2009, Section 3, Figure 3).
RECTANGLE_RANKING = ("fem_cubic", "fem_cubic_lumped", "fem_linear", "meyer", "desbrun")

#: A same-index median error above this, with a best-match median below `REORDERED_BELOW`,
#: is read as "accurate eigenfunctions in another order" rather than as wrong functions.
SATURATED_ABOVE = 0.5
REORDERED_BELOW = 0.3
#: The bottom of the error plots.
FLOOR = 1e-7
#: A median error below this is rounding: the operator's eigenvectors are the exact samples.
EXACT_BELOW = 1e-10
#: The file names of the paper's figures among the error plots; other cases get
#: ``errors_<case>.png``.
FIGURE_NAMES = {"rectangle, jittered": "figure3_rectangle.png", "sphere": "figure4_sphere.png"}


@dataclass(frozen=True, eq=False)
class Result:
    """One operator on one mesh of the study.

    Attributes
    ----------
    case : Case
    kind : str
    refined : bool
        On ``subdivide(case.mesh, 3)`` rather than on ``case.mesh``.
    score : Score or None
        None when the operator could not be built or solved there (see `note`).
    order : int
        Polynomial order of the operator (1 for the vertex-based ones); 0 if it was not built.
    note : str
        Why it was skipped, or the shift the solver needed.
    error : str
        Empty, or the error of a run that failed (``"SolverError: ..."``): a solve or score that
        raised, as opposed to an operator that does not apply to the mesh (Belkin's on a mesh
        with boundary), which is skipped by design and noted in `note`.
    """

    case: Case
    kind: str
    refined: bool
    score: Score | None
    order: int = 0
    note: str = ""
    error: str = ""

    @property
    def label(self) -> str:
        return f"{self.kind} (9x refined)" if self.refined else self.kind

    @property
    def failed(self) -> bool:
        """The run failed (see `error`)."""
        return bool(self.error)


@dataclass(frozen=True, eq=False)
class Study:
    """Every `Result` of a run, and the number of eigenpairs each was scored on."""

    results: list[Result]
    k: int

    def find(self, case: str, kind: str, refined: bool = False) -> Result | None:
        """The result of `kind` on the case named `case`, or None.

        Parameters
        ----------
        case : str
            A name of `case_names`.
        kind : str
            An operator kind.
        refined : bool
            The run on the 9x refined mesh.

        Returns
        -------
        Result or None
        """
        for result in self.results:
            if (result.case.name, result.kind, result.refined) == (case, kind, refined):
                return result
        return None

    @property
    def case_names(self) -> list[str]:
        return list(dict.fromkeys(result.case.name for result in self.results))

    @property
    def failures(self) -> tuple[Failure, ...]:
        """Every run that failed, with its error; the other runs were scored."""
        return tuple(
            Failure("validation", f"{r.label} on the {r.case.name}", "", r.error)
            for r in self.results
            if r.failed
        )


def run_study(
    cases: Sequence[Case] | None = None,
    kinds: Iterable[str] | None = None,
    k: int = 200,
    refine: bool = True,
    progress: bool = False,
) -> Study:
    """Score every operator on every case against the exact eigenfunctions.

    Parameters
    ----------
    cases : sequence of Case, optional
        Default `study_cases()` (rectangles, cylinders, the sphere at ~1,000 vertices).
    kinds : iterable of str, optional
        Operator kinds; default every kind of `operator_kinds()`.
    k : int
        Eigenpairs per operator (the paper: 200).
    refine : bool
        Also run the linear operators on the 9x refined mesh (Figures 3 and 4, right).
    progress : bool
        Print one line per operator solved.

    Returns
    -------
    Study
        An operator that cannot be built on a mesh (Belkin on meshes with boundary) gets a
        `Result` with ``score=None`` and the reason in `note`; a run that fails for any other
        reason (the solve, the score, the refinement) gets ``score=None`` and its error in
        `error`, listed in `Study.failures`, and the study goes on with the others.

    Raises
    ------
    OperatorError
        An unknown operator kind in `kinds`, or `k` not a positive integer.
    """
    cases = study_cases() if cases is None else list(cases)
    kinds = list(operator_kinds()) if kinds is None else list(kinds)
    if not isinstance(k, (int, np.integer)) or isinstance(k, bool) or k < 1:
        raise OperatorError(f"run_study: k must be a positive integer (eigenpairs), got {k!r}")
    unknown = sorted(set(kinds) - set(operator_kinds()))
    if unknown:
        raise OperatorError(f"run_study: unknown operator kinds {unknown}; see operator_kinds()")
    results = []
    for case in cases:
        coarse = [_run(case, case.mesh, kind, False, k, progress) for kind in kinds]
        results += coarse
        if refine:
            linear = [r.kind for r in coarse if r.order == 1]
            failures = []
            fine = attempt(lambda case=case: subdivide(case.mesh, 3), failures, "validation", "")
            if fine is None:
                error = f"refinement failed: {failures[0].error}"
                results += [Result(case, kind, True, None, 1, error, error) for kind in linear]
            else:
                results += [_run(case, fine, kind, True, k, progress) for kind in linear]
    return Study(results, k)


def _run(case: Case, mesh, kind: str, refined: bool, k: int, progress: bool) -> Result:
    try:
        operator = laplacian(mesh, kind, boundary=case.boundary)
    except OperatorError as exc:
        return Result(case, kind, refined, None, 0, "not built: " + str(exc).split(";")[0])
    except Exception as exc:  # noqa: BLE001 - one failing run must not stop the study
        error = f"{type(exc).__name__}: {exc}"
        return Result(case, kind, refined, None, 0, error, error)
    try:
        spectrum = eigensolve(operator, k)
        scored = score(spectrum, case.exact)
    except Exception as exc:  # noqa: BLE001 - one failing run must not stop the study
        error = f"{type(exc).__name__}: {exc}"
        return Result(case, kind, refined, None, operator.order, str(exc), error)
    # Levy's operator is indefinite on uneven masses: eigensolve shifts below its spectrum.
    note = "" if operator.semidefinite else f"indefinite stiffness: shift {spectrum.sigma:.3g}"
    result = Result(case, kind, refined, scored, operator.order, note)
    if progress:
        errors = result.score.eigenfunction_errors
        print(
            f"{case.name:24s} {result.label:32s} {operator.n_dofs:6d} DOFs  median error "
            f"{np.median(errors):.2e}  {note}",
            flush=True,
        )
    return result


def _range_errors(errors: np.ndarray, first: int, last: int) -> np.ndarray:
    return errors[first - 1 : min(last, errors.size)]


@dataclass(frozen=True)
class ErrorRow:
    """One line of the error table (`error_rows`): an operator on a mesh.

    Attributes
    ----------
    case : str
    operator : str
    mesh : str
        ``"coarse"`` or ``"9x refined"``.
    dofs : int or None
        None when the run has no score.
    medians, maxima : tuple of float
        The median and the largest eigenfunction error over each range of `RANGES` (NaN for a
        range beyond k); empty without a score.
    best_match_median : float or None
        The median best-match error over the last range (`best_match_errors`).
    note : str
        Why the run was skipped or failed, or the solver's shift.
    """

    case: str
    operator: str
    mesh: str
    dofs: int | None = None
    medians: tuple = ()
    maxima: tuple = ()
    best_match_median: float | None = None
    note: str = ""

    def to_dict(self) -> dict:
        """The table's columns by name: ``median a-b`` and ``max a-b`` for each range."""
        row = {"case": self.case, "operator": self.operator, "mesh": self.mesh}
        if self.dofs is None:
            row["note"] = self.note
            return row
        row["dofs"] = self.dofs
        for (first, last), median, maximum in zip(RANGES, self.medians, self.maxima, strict=True):
            row[f"median {first}-{last}"] = median
            row[f"max {first}-{last}"] = maximum
        first, last = RANGES[-1]
        row[f"best match median {first}-{last}"] = self.best_match_median
        row["note"] = self.note
        return row


def error_rows(study: Study) -> list[ErrorRow]:
    """One row per operator and mesh: median and max error over each of `RANGES`.

    Parameters
    ----------
    study : Study
        From `run_study`.

    Returns
    -------
    list of ErrorRow
        Runs without a score (skipped or failed) carry the reason in ``note``.
    """
    rows = []
    for result in study.results:
        mesh = "9x refined" if result.refined else "coarse"
        if result.score is None:
            note = f"failed: {result.error}" if result.failed else result.note
            rows.append(ErrorRow(result.case.name, result.kind, mesh, note=note))
            continue
        errors = result.score.eigenfunction_errors
        parts = [_range_errors(errors, first, last) for first, last in RANGES]
        best = _range_errors(result.score.best_match_errors, *RANGES[-1])
        rows.append(
            ErrorRow(
                result.case.name,
                result.kind,
                mesh,
                result.score.n_dofs,
                tuple(float(np.median(p)) if p.size else np.nan for p in parts),
                tuple(float(p.max()) if p.size else np.nan for p in parts),
                float(np.median(best)) if best.size else np.nan,
                result.note,
            )
        )
    return rows


def _median(result: Result | None, first: int, last: int, best: bool = False) -> float:
    if result is None or result.score is None:
        return np.nan
    errors = result.score.best_match_errors if best else result.score.eigenfunction_errors
    part = _range_errors(errors, first, last)
    return float(np.median(part)) if part.size else np.nan


def _why(pairs: list[tuple[Result, Result]], first: int, last: int) -> str:
    """The cause of each inverted pair (claimed better, claimed worse) of a failed ranking.

    Three causes are told apart from the numbers: an operator that reproduces the sampled exact
    eigenfunctions to rounding; same-index errors saturated by reordered eigenvalues (accurate
    functions, as `best_match_errors` shows, in another order); functions that are wrong. Any
    other inversion is reported as it is.
    """
    causes = []
    for better, worse in pairs:
        m_better, m_worse = _median(better, first, last), _median(worse, first, last)
        if m_worse < EXACT_BELOW:
            causes.append(
                f"{worse.label} is exact to rounding ({m_worse:.1g}): its eigenvectors are the "
                "sampled exact eigenfunctions (Meyer's operator on a grid of right triangles is "
                "the 5-point finite-difference Laplacian, whose eigenvectors are sampled cosines)"
            )
        elif m_better > SATURATED_ABOVE and m_worse > SATURATED_ABOVE:
            reordered = [
                r.label for r in (better, worse) if _median(r, first, last, True) < REORDERED_BELOW
            ]
            causes.append(
                f"{better.label} {m_better:.2g} and {worse.label} {m_worse:.2g} both saturate"
                + (
                    f"; {', '.join(reordered)} accurate in another order (best-match median "
                    f"< {REORDERED_BELOW}): discrete eigenvalues reordered against the exact ones"
                    if reordered
                    else "; the functions themselves are wrong (best-match median "
                    f">= {REORDERED_BELOW})"
                )
            )
        elif m_better > SATURATED_ABOVE and _median(better, first, last, True) < REORDERED_BELOW:
            causes.append(
                f"{better.label} {m_better:.2g} saturates although accurate in another order "
                f"(best-match median {_median(better, first, last, True):.2g}): reordered "
                "eigenvalues"
            )
        else:
            causes.append(f"{better.label} {m_better:.2g} is not below {worse.label} {m_worse:.2g}")
    return "; ".join(dict.fromkeys(causes))


@dataclass(frozen=True)
class RankingRow:
    """One claim of the paper on one case, and whether it held in each range (`ranking_rows`).

    Attributes
    ----------
    case : str
    claim : str
        E.g. ``"fem_cubic < fem_cubic_lumped < fem_linear < meyer < desbrun"``.
    verdicts : tuple of str
        One a range of `RANGES`: ``"held: ..."`` or ``"failed: ..."`` with the medians, or
        ``"n/a"`` when an operator is missing or k is below the range.
    why : tuple of str
        One a range: the cause of a failed ranking ("" where it held).
    """

    case: str
    claim: str
    verdicts: tuple
    why: tuple

    def to_dict(self) -> dict:
        """The table's columns by name: one a range, and ``why <range>`` where it failed."""
        row = {"case": self.case, "claim": self.claim}
        for (first, last), verdict, why in zip(RANGES, self.verdicts, self.why, strict=True):
            row[f"{first}-{last}"] = verdict
            if why:
                row[f"why {first}-{last}"] = why
        return row


def _chain_row(study: Study, case: str, claim: str, chain: list[Result]) -> RankingRow:
    verdicts, whys = [], []
    missing = [r for r in chain if r is None or r.score is None]
    for first, last in RANGES:
        if missing or study.k < last:
            verdicts.append("n/a")
            whys.append("")
            continue
        medians = [_median(r, first, last) for r in chain]
        inverted = [
            (chain[i], chain[i + 1]) for i in range(len(chain) - 1) if medians[i] >= medians[i + 1]
        ]
        if not inverted:
            verdicts.append("held: " + " < ".join(f"{m:.2g}" for m in medians))
            whys.append("")
        else:
            verdicts.append(
                "failed: "
                + ", ".join(f"{r.label} {m:.2g}" for r, m in zip(chain, medians, strict=True))
            )
            whys.append(_why(inverted, first, last))
    return RankingRow(case, claim, tuple(verdicts), tuple(whys))


def _best_row(
    study: Study, case: str, claim: str, best: Result | None, others: list[Result]
) -> RankingRow:
    verdicts, whys = [], []
    others = [r for r in others if r is not None and r.score is not None and r is not best]
    for first, last in RANGES:
        if best is None or best.score is None or not others or study.k < last:
            verdicts.append("n/a")
            whys.append("")
            continue
        mine = _median(best, first, last)
        beaten = [r for r in others if _median(r, first, last) <= mine]
        if not beaten:
            verdicts.append(
                f"held: {mine:.2g} < {min(_median(r, first, last) for r in others):.2g}"
            )
            whys.append("")
        else:
            verdicts.append(
                f"failed: {best.label} {mine:.2g} vs "
                + ", ".join(f"{r.label} {_median(r, first, last):.2g}" for r in beaten)
            )
            whys.append(_why([(best, r) for r in beaten], first, last))
    return RankingRow(case, claim, tuple(verdicts), tuple(whys))


def ranking_rows(study: Study) -> list[RankingRow]:
    """Whether the paper's rankings held on each case, per index range of `RANGES`.

    The claims (Reuter et al. 2009, Section 3): on the rectangle (and here also the cylinder)
    cubic < lumped cubic < linear FEM < Meyer < Desbrun on the coarse mesh; on every case cubic
    FEM on the coarse mesh below every linear method on the 9x refined one; on the sphere Belkin
    below every other linear method for the high eigenfunctions, on the coarse mesh and after
    refinement, where it also beats lumped cubic FEM. A ranking holds in a range when the
    medians over it are in the claimed strict order.

    Parameters
    ----------
    study : Study
        From `run_study`.

    Returns
    -------
    list of RankingRow
    """
    rows = []
    for case in study.case_names:
        domain = next(r.case.domain for r in study.results if r.case.name == case)
        coarse = [r for r in study.results if r.case.name == case and not r.refined]
        refined = [r for r in study.results if r.case.name == case and r.refined]
        if domain in ("rectangle", "cylinder"):
            chain = [study.find(case, kind) for kind in RECTANGLE_RANKING]
            rows.append(_chain_row(study, case, " < ".join(RECTANGLE_RANKING), chain))
        if refined:
            rows.append(
                _best_row(
                    study,
                    case,
                    "fem_cubic < every linear method 9x refined",
                    study.find(case, "fem_cubic"),
                    refined,
                )
            )
        if domain == "sphere":
            linear = [r for r in coarse if r.order == 1]
            rows.append(
                _best_row(
                    study,
                    case,
                    "belkin < every other linear method",
                    study.find(case, "belkin"),
                    linear,
                )
            )
            if refined:
                rows.append(
                    _best_row(
                        study,
                        case,
                        "belkin 9x refined < every linear method 9x refined and fem_cubic_lumped",
                        study.find(case, "belkin", True),
                        [*refined, study.find(case, "fem_cubic_lumped")],
                    )
                )
    return rows


def markdown_table(rows: list, digits: int = 3) -> str:
    """A GitHub markdown table of `rows`, columns in order of first appearance.

    Floats are written with `digits` significant digits; missing entries stay empty.

    Parameters
    ----------
    rows : list of dict, ErrorRow or RankingRow
        E.g. from `error_rows` or `ranking_rows` (rows with a ``to_dict`` are written by it).
    digits : int
        Significant digits of floats.

    Returns
    -------
    str
        The header, the separator and one line a row, each ending with a newline.
    """
    rows = [row.to_dict() if hasattr(row, "to_dict") else row for row in rows]
    columns = list(dict.fromkeys(key for row in rows for key in row))

    def cell(value) -> str:
        if value is None:
            return ""
        if isinstance(value, float):
            return "" if np.isnan(value) else f"{value:.{digits}g}"
        return str(value).replace("|", "\\|")

    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(cell(row.get(c)) for c in columns) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _figure(width: float, height: float, ncols: int, nrows: int = 1):
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height), layout="constrained")
    axes = figure.subplots(nrows, ncols, squeeze=False)
    return figure, axes


def plot_errors(study: Study, case: str, path: str | Path) -> Path:
    """Figure 3 or 4 of the paper: error against eigenfunction number for one case.

    Left: every operator on the coarse mesh. Right: the linear operators on the 9x refined mesh
    against cubic FEM (full and lumped) on the coarse one, which has the same DOFs. Log scale,
    so that errors from 1e-6 to 1 read on one plot; errors below `FLOOR` (exact to rounding, as
    Meyer's on grids of right triangles) are drawn on the bottom edge.

    Parameters
    ----------
    study : Study
    case : str
        A name of `study.case_names`.
    path : str or Path
        The PNG file to write (folders are created).

    Returns
    -------
    Path

    Raises
    ------
    OperatorError
        `case` is not a case of the study.
    """
    if case not in study.case_names:
        raise OperatorError(f"plot_errors: no case {case!r} in the study; has {study.case_names}")
    results = [r for r in study.results if r.case.name == case and r.score is not None]
    coarse = [r for r in results if not r.refined]
    right = [r for r in results if r.refined] + [
        r for r in coarse if r.kind in ("fem_cubic", "fem_cubic_lumped")
    ]
    figure, axes = _figure(13, 6.2, 2)
    palette = [f"C{i}" for i in range(10)] + ["black", "magenta", "lime", "navy"]
    colours = {kind: palette[i % len(palette)] for i, kind in enumerate(operator_kinds())}
    for ax, group, title in (
        (axes[0, 0], coarse, f"{case}: coarse mesh"),
        (axes[0, 1], right, "linear methods 9x refined vs cubic FEM coarse"),
    ):
        for r in group:
            errors = r.score.eigenfunction_errors
            style = "-" if r.order > 1 else ("--" if r.refined else "-")
            ax.semilogy(
                np.arange(1, errors.size + 1),
                np.maximum(errors, FLOOR),
                style,
                color=colours.get(r.kind, "k"),
                lw=1.0,
                label=f"{r.label} ({r.score.n_dofs})",
            )
        ax.set_ylim(FLOOR, 2.0)
        ax.set_xlabel("eigenfunction number")
        ax.set_ylabel("error to the exact eigenspace")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    return path


def plot_all_errors(study: Study, out: str | Path) -> list[Path]:
    """`plot_errors` for every case of the study, into one folder.

    Parameters
    ----------
    study : Study
    out : str or Path
        The folder (created).

    Returns
    -------
    list of Path
        In the order of `study.case_names`: `FIGURE_NAMES` for the paper's Figures 3 and 4,
        ``errors_<case>.png`` (``", "`` written ``"_"``) for the others.
    """
    out = Path(out)
    return [
        plot_errors(
            study, case, out / FIGURE_NAMES.get(case, "errors_" + case.replace(", ", "_") + ".png")
        )
        for case in study.case_names
    ]


def plot_eigenfunction(
    out: str | Path,
    index: int = 24,
    n_vertices: int = 1000,
    non_uniform: str = "graded",
) -> list[Path]:
    """Figures 1 and 2 of the paper: the `index`-th Dirichlet eigenfunction of the curved rectangle.

    Drawn in the (x, y) plane of the flat rectangle (the shell unrolled, an isometry), with the
    zero level set in green. Figure 1: the uniform and the non-uniform mesh and the exact
    eigenfunction; Figure 2: linear FEM (top) and cubic FEM (bottom) on the uniform, the
    non-uniform and the 9x refined non-uniform mesh, each panel with its projection error.

    Parameters
    ----------
    out : str or Path
        Folder for ``figure1_curved_rectangle.png`` and ``figure2_eigenfunction_<index>.png``.
    index : int
        Eigenfunction number, counting from 1 (the paper: 24).
    n_vertices : int
        Size of the meshes.
    non_uniform : {"jittered", "graded"}
        Layout of the non-uniform mesh.

    Returns
    -------
    list of Path
    """
    from matplotlib.tri import Triangulation

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    exact = ExactCylinder(boundary="dirichlet")
    uniform = cylinder_mesh("uniform", exact.a, exact.b, n_vertices)
    uneven = cylinder_mesh(non_uniform, exact.a, exact.b, n_vertices)
    modes = exact.modes(index)
    target = slice(index - 1, index)

    def panel(ax, mesh, values, title):
        x, y = exact.parameters(mesh.vertices)
        triangulation = Triangulation(x, y, mesh.faces)
        limit = np.abs(values).max()
        ax.tricontourf(triangulation, values, levels=np.linspace(-limit, limit, 21), cmap="RdBu_r")
        ax.tricontour(triangulation, values, levels=[0.0], colors="limegreen", linewidths=1.5)
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])

    figure, axes = _figure(10, 3.2, 3)
    for ax, mesh, name in ((axes[0, 0], uniform, "uniform"), (axes[0, 1], uneven, non_uniform)):
        x, y = exact.parameters(mesh.vertices)
        ax.triplot(Triangulation(x, y, mesh.faces), lw=0.3, color="0.3")
        ax.set_aspect("equal")
        ax.set_title(f"{name} mesh, {mesh.n_vertices} vertices", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fine = subdivide(uniform, 4)
    panel(
        axes[0, 2],
        fine,
        exact.eigenfunctions(fine.vertices, modes)[:, target][:, 0],
        f"exact eigenfunction {index}",
    )
    first = out / "figure1_curved_rectangle.png"
    figure.savefig(first, dpi=110)

    figure, axes = _figure(10, 6.0, 3, 2)
    meshes = (
        (uniform, "uniform"),
        (uneven, non_uniform),
        (subdivide(uneven, 3), f"{non_uniform}, 9x refined"),
    )
    for row, kind in enumerate(("fem_linear", "fem_cubic")):
        for col, (mesh, name) in enumerate(meshes):
            operator = laplacian(mesh, kind, boundary="dirichlet")
            spectrum = eigensolve(operator, index)
            mass = l2_mass(operator)
            values = spectrum.eigenvectors[:, target][:, 0]
            reference = exact.eigenfunctions(operator.dof_positions, modes)[:, target][:, 0]
            sign = np.sign(values @ (mass @ reference)) or 1.0
            error = projection_errors(spectrum.eigenvectors, operator.dof_positions, mass, exact)[
                index - 1
            ]
            shown, _ = dof_mesh(operator)
            panel(
                axes[row, col],
                shown,
                sign * values,
                f"{kind}, {name} ({operator.n_dofs} DOFs)\nerror {error:.2g}",
            )
    second = out / f"figure2_eigenfunction_{index}.png"
    figure.savefig(second, dpi=110)
    return [first, second]
