"""The built-in demo: eigenfunctions and nodal domains of a built-in shape, as pictures.

Run ``nodalgraph-demo --out out/`` (or ``python -m nodalgraph.demo``). It needs no data: the shape
is a model of the built-in synthetic collection (or the icosphere). The folder gets
``eigenfunctions.png``, ``nodal_domains.png``, ``segmentation.ply`` and ``eigenvalues.txt``, all
at once when the run succeeds (see `nodalgraph.cli` for the exit statuses).
"""

from __future__ import annotations

import numpy as np

from . import (
    courant_report,
    eigensolve,
    icosphere,
    laplacian,
    nodal_segmentation,
    operator_kinds,
    synthetic_classes,
    synthetic_shape,
    write_ply,
)
from .cli import Parser, StagedFolder, UsageError, command, folder_path, int_at_least
from .render import render_eigenfunctions, render_nodal_domains

PROG = "nodalgraph-demo"


@command(PROG)
def main(argv: list[str] | None = None) -> int:
    """Run the demo; see ``nodalgraph-demo --help``.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 done, 2 a bad argument (one line on stderr), 130 interrupted.
    """
    parser = Parser(
        prog=PROG,
        description=(
            "Compute Laplace-Beltrami eigenfunctions of a built-in shape, cut it into the nodal "
            "domains of each, and draw them (PNG) and write one segmentation (PLY)."
        ),
    )
    shapes = ["sphere", *synthetic_classes()]
    parser.add_argument("--out", type=folder_path, default="out", help="output folder (out/)")
    parser.add_argument(
        "--shape", default="biped", choices=shapes, help="built-in shape (biped)", metavar="SHAPE"
    )
    parser.add_argument(
        "--kind", default="fem_cubic", choices=sorted(operator_kinds()), help="operator (fem_cubic)"
    )
    parser.add_argument(
        "--k",
        type=int_at_least(2),
        default=16,
        help="number of eigenpairs, at least 2: the first eigenfunction is constant (16)",
    )
    parser.add_argument(
        "--seed", type=int_at_least(0), default=0, help="seed of the synthetic shape (0)"
    )
    args = parser.parse_args(argv)
    if args.shape == "sphere":
        mesh = icosphere(4)
    else:
        mesh = synthetic_shape(args.shape, random_state=args.seed)
    operator = laplacian(mesh, args.kind)
    if args.k > operator.free_dofs.size:
        raise UsageError(
            f"argument --k: {args.k} eigenpairs asked, but {args.kind} on the {args.shape} has "
            f"{operator.free_dofs.size} DOFs; ask for --k {operator.free_dofs.size} or fewer"
        )
    spectrum = eigensolve(operator, k=args.k)
    with StagedFolder(args.out) as staged:
        pictures = [
            render_eigenfunctions(spectrum, staged.path / "eigenfunctions.png"),
            render_nodal_domains(spectrum, staged.path / "nodal_domains.png"),
        ]
        segmentation = write_ply(
            nodal_segmentation(spectrum, min(6, args.k)),
            staged.path / "segmentation.ply",
            colors="sign",
        )
        eigenvalues = staged.path / "eigenvalues.txt"
        np.savetxt(eigenvalues, spectrum.eigenvalues)
        written = [*pictures, segmentation, eigenvalues]
    print(f"{mesh!r}\n{spectrum!r}")
    print(courant_report(spectrum))
    for path in written:
        print(f"wrote {staged.final(path)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
