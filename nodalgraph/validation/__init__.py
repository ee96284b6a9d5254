"""The correctness study of Reuter et al. 2009, Section 3, as a library module.

Exact spectra of the rectangle, the cylinder shell and the sphere (`exact`), the test meshes
(`meshes`), the paper's eigenfunction error for any library's output (`error`), and the study
that draws Figures 1-4 and writes the closing table (`study`; ``python -m nodalgraph.validation
--out DIR`` runs it all).
"""

from .error import Score, best_match_errors, eigenvalue_errors, l2_mass, projection_errors, score
from .exact import ExactCylinder, ExactRectangle, ExactSolution, ExactSphere, Modes
from .meshes import Case, cylinder_mesh, rectangle_mesh, sphere_mesh, study_cases
from .study import (
    ErrorRow,
    RankingRow,
    Result,
    Study,
    error_rows,
    markdown_table,
    plot_all_errors,
    plot_eigenfunction,
    plot_errors,
    ranking_rows,
    run_study,
)

__all__ = [
    "Case",
    "ErrorRow",
    "ExactCylinder",
    "ExactRectangle",
    "ExactSolution",
    "ExactSphere",
    "Modes",
    "RankingRow",
    "Result",
    "Score",
    "Study",
    "best_match_errors",
    "cylinder_mesh",
    "eigenvalue_errors",
    "error_rows",
    "l2_mass",
    "markdown_table",
    "plot_all_errors",
    "plot_eigenfunction",
    "plot_errors",
    "projection_errors",
    "ranking_rows",
    "rectangle_mesh",
    "run_study",
    "score",
    "sphere_mesh",
    "study_cases",
]
