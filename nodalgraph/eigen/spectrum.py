"""The `Spectrum` value: the lowest eigenpairs of an operator and how they were found."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..operators.base import Operator


def _read_only(values) -> np.ndarray:
    """`values` as a float64 array that cannot be written through: a read-only view, so that
    an array the caller passes keeps its own flags (no copy where it is float64 already)."""
    array = np.asarray(values, dtype=np.float64).view()
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class Spectrum:
    """The lowest eigenpairs of an operator.

    Attributes
    ----------
    operator : Operator
        What was solved.
    eigenvalues : ndarray, shape (k,)
        Ascending; read-only.
    eigenvectors : ndarray, shape (n_dofs, k)
        Function values at every DOF (zero at Dirichlet DOFs), orthonormal in
        ``operator.function_mass``; each column's sign makes its entry of largest magnitude
        positive (the lowest such index on ties, within a relative 1e-8). Read-only.
    residuals : ndarray, shape (k,)
        Normwise backward errors ``|A y - lambda B y| / ((|A|_1 + |lambda| |B|_1) |y|)``
        (Higham and Higham 1998, Theorem 3.1). Read-only.
    method : str
        Which solver and factorization produced it.
    sigma : float
        The shift used (0 for the dense path).
    info : Mapping
        Read-only counts of the run: for the block method ``n_solves`` (right-hand sides solved
        with the factorization), ``basis_size``, ``block_size``, ``reorthogonalized_steps``
        (block steps whose full reorthogonalization was applied) and ``first_block_size`` when
        a cluster made it enlarge the block; for ARPACK ``basis_size`` and, after a failed
        block attempt, ``fallback`` (why); ``shift_attempts`` when the default shift had to be
        replaced.
    """

    operator: Operator
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    residuals: np.ndarray
    method: str
    sigma: float = 0.0
    info: Mapping = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("eigenvalues", "eigenvectors", "residuals"):
            object.__setattr__(self, name, _read_only(getattr(self, name)))
        object.__setattr__(self, "sigma", float(self.sigma))
        object.__setattr__(self, "info", MappingProxyType(dict(self.info)))

    @property
    def k(self) -> int:
        """How many eigenpairs."""
        return int(self.eigenvalues.size)

    def __repr__(self) -> str:
        return (
            f"Spectrum(k={self.k}, kind={self.operator.kind!r}, method={self.method!r}, "
            f"max_residual={self.residuals.max():.1e})"
        )
