"""Automatic compositions of nodal domains: the parts of a shape cut off by short nodal lines.

Reuter et al. 2009 (Section 4.2, Figure 12) compose a segmentation by hand from nodal domains of
several eigenfunctions (the head and legs from one, the arms from another). `protrusion_composition`
makes that choice automatically with one scale-free criterion, `cut_ratio`: how short a domain's
boundary is against the cut of a round sphere of the same area. It is the best segmentation of
the Princeton benchmark study (`nodalgraph.studies.psb`).
"""

from __future__ import annotations

from numbers import Real

import numpy as np

from .eigen import Spectrum
from .errors import NodalError
from .nodal import NodalDecomposition, nodal_domains
from .segmentation import compose_segmentation

__all__ = [
    "CAP_CUT_RATIO",
    "HALF_CUT_RATIO",
    "HALF_FRACTION",
    "MIN_FRACTION",
    "cut_ratio",
    "protrusion_composition",
]

#: Defaults of `protrusion_composition`, fixed before the benchmark run (see its Notes).
CAP_CUT_RATIO = 1.0 / np.sqrt(2.0)
HALF_CUT_RATIO = 0.5
HALF_FRACTION = 0.4
MIN_FRACTION = 0.005


def cut_ratio(decomposition) -> np.ndarray:
    """Each domain's boundary length relative to the cut of a round sphere of the same area.

    A round sphere of area ``A`` split into a cap of area fraction ``a`` and its complement has a
    cut circle of length ``sqrt(4 pi A a (1 - a))`` (the cap of height ``h = 2 R a`` has radius
    ``sqrt(h (2R - h))``). The ratio is 1 for every cap of a sphere, small for a domain cut off at
    a neck (a limb: its boundary is the limb's girth, its area its length times that girth).

    Parameters
    ----------
    decomposition : NodalDecomposition

    Returns
    -------
    ndarray, shape (n_domains,)
        ``boundary_lengths / sqrt(4 pi A_d (1 - A_d / A))``, ``A`` the mesh's area (inf for a
        domain covering everything). Read-only.

    Raises
    ------
    NodalError
        `decomposition` not a NodalDecomposition.
    """
    if not isinstance(decomposition, NodalDecomposition):
        raise NodalError(
            "cut_ratio: decomposition must be a NodalDecomposition (ng.nodal_domains), got "
            f"{type(decomposition).__name__}"
        )
    total = decomposition.mesh.area
    areas = decomposition.areas
    sphere_cut = np.sqrt(4.0 * np.pi * areas * np.clip(1.0 - areas / total, 0.0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(sphere_cut > 0, decomposition.boundary_lengths / sphere_cut, np.inf)
    ratio.flags.writeable = False
    return ratio


def protrusion_composition(
    spectrum,
    n: int = 15,
    *,
    cap_ratio: float = CAP_CUT_RATIO,
    half_ratio: float = HALF_CUT_RATIO,
    half_fraction: float = HALF_FRACTION,
    min_fraction: float = MIN_FRACTION,
):
    """An automatic composition of nodal domains: the parts cut off by short nodal lines.

    Reuter et al. 2009 (Section 4.2, Figure 12) compose by hand the head, arms and legs, each
    taken from the eigenfunction that cuts it off best. This picks such domains automatically
    from eigenfunctions ``2..n``:

    1. candidates: domains of at least `min_fraction` of the area whose `cut_ratio` is below
       `cap_ratio` (below `half_ratio` when they cover more than `half_fraction` of the area:
       splitting a shape in two needs a clear neck). The whole boundary counts, so a part
       attached at both ends (a cup's handle, a chair's bar) qualifies when both cuts are short;
    2. greedy in ascending cut ratio, a candidate is kept unless it partly overlaps a kept one
       (nested parts, a hand inside an arm, are kept: overlap above 90% of the smaller and the
       smaller under half the larger);
    3. `ng.compose_segmentation` paints the kept domains from the largest to the smallest (so
       nested parts stay visible) and splits the rest into its connected components.

    Parameters
    ----------
    spectrum : Spectrum
        At least `n` eigenpairs of a closed mesh.
    n : int
        The last eigenfunction index considered (the paper looks at the first 15).
    cap_ratio, half_ratio : float
        The cut-ratio thresholds above, finite and > 0.
    half_fraction, min_fraction : float
        The area fractions above, in [0, 1].

    Returns
    -------
    Segmentation

    Raises
    ------
    NodalError
        `spectrum` not a Spectrum, `n` outside ``2..spectrum.k``, or a threshold out of range.

    Notes
    -----
    The criterion is intrinsic (area and nodal-line length) and scale free. Every choice (the
    thresholds, keeping nested parts, counting every boundary loop) was made on a third of the
    development models of the Princeton Segmentation Benchmark (Chen et al. 2009; ids ending in 1,
    4 or 7, ``design`` in `nodalgraph.studies.psb.psb_study`), the other two thirds were only
    scored afterwards. ``1/sqrt(2)`` is the ratio of the cap of a cylinder of radius r
    and length r at small area fraction (``2 pi r / sqrt(4 pi 2 pi r^2)``): a part at least as
    long as it is wide; ``1/2`` for halves.
    """
    if not isinstance(spectrum, Spectrum):
        raise NodalError(
            "protrusion_composition: spectrum must be a Spectrum (from ng.eigensolve), got "
            f"{type(spectrum).__name__}"
        )
    if (
        isinstance(n, (bool, np.bool_))
        or not isinstance(n, (int, np.integer))
        or not 2 <= n <= spectrum.k
    ):
        raise NodalError(f"protrusion_composition: n must lie in 2..{spectrum.k}, got {n!r}")
    for name, value, low, high in (
        ("cap_ratio", cap_ratio, 0.0, np.inf),
        ("half_ratio", half_ratio, 0.0, np.inf),
        ("half_fraction", half_fraction, 0.0, 1.0),
        ("min_fraction", min_fraction, 0.0, 1.0),
    ):
        if (
            isinstance(value, (bool, np.bool_))
            or not isinstance(value, Real)
            or not (np.isfinite(value) and low <= value <= high)
        ):
            raise NodalError(
                f"protrusion_composition: {name} must be a finite number in [{low:g}, {high:g}], "
                f"got {value!r}"
            )
    decompositions = [nodal_domains(spectrum, i) for i in range(2, int(n) + 1)]
    return _compose_protrusions(
        spectrum, decompositions, cap_ratio, half_ratio, half_fraction, min_fraction
    )


def _compose_protrusions(
    spectrum, decompositions, cap_ratio, half_ratio, half_fraction, min_fraction
):
    """`protrusion_composition` from the decompositions of eigenfunctions 2..n, in order."""
    mesh = spectrum.operator.mesh
    total = mesh.area
    candidates = []
    for i, decomposition in enumerate(decompositions, start=2):
        fraction = decomposition.areas / total
        ratio = cut_ratio(decomposition)
        limit = np.where(fraction > half_fraction, half_ratio, cap_ratio)
        chosen = (fraction >= min_fraction) & (ratio < limit)
        for domain in np.flatnonzero(chosen):
            mask = decomposition.face_labels == domain
            candidates.append((float(ratio[domain]), i, int(domain), mask))
    candidates.sort(key=lambda c: (c[0], c[1], c[2]))
    weights = mesh.face_areas
    kept = []
    for candidate in candidates:
        mask = candidate[3]
        area = weights[mask].sum()
        compatible = True
        for other in kept:
            common = weights[mask & other[3]].sum()
            if common == 0:
                continue
            small, large = sorted((area, weights[other[3]].sum()))
            if not (common > 0.9 * small and small < 0.5 * large):
                compatible = False
                break
        if compatible:
            kept.append(candidate)
    kept.sort(key=lambda c: (-weights[c[3]].sum(), c[1], c[2]))
    return compose_segmentation(spectrum, [(i, d) for _, i, d, _ in kept])
