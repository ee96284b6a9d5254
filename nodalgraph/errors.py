"""The package's exception and warning family.

Every error a user can trigger by passing bad input is raised at the boundary of the library as one
of these, with a message naming the argument or file, the defect, the counts and the first
offending indices, and what to change.

One convention: a function raises the exception of the stage that owns it, for a bad argument and
for bad data alike.

============================  ===================================================================
stage                         exception
============================  ===================================================================
meshes (files, arrays,        `MeshError`
noise, simplification)
operators                     `OperatorError`
eigensolver                   `SolverError`
nodal sets, domains,          `NodalError`
segmentations, their measures,
critical points
descriptors and their         `DescriptorError`
distances
pictures and output files     `RenderError`
============================  ===================================================================
"""

from __future__ import annotations

import numpy as np


class NodalGraphError(Exception):
    """Base class of every exception raised on purpose by nodalgraph."""


class MeshError(NodalGraphError, ValueError):
    """A mesh is malformed: bad coordinates, bad faces, non-manifold, unreadable file."""


class OperatorError(NodalGraphError, ValueError):
    """An operator cannot be built: unknown kind, bad option, unsupported mesh."""


class SolverError(NodalGraphError, RuntimeError):
    """The eigensolver was asked for something impossible or did not converge."""


class NodalError(NodalGraphError, ValueError):
    """Bad input to the nodal-set and nodal-domain functions (index, values, shapes)."""


class DescriptorError(NodalGraphError, ValueError):
    """Bad input to `describe` or `descriptor_distance`: unknown kind or parameter, a spectrum
    too short for the parameters, descriptors of different kinds or parameters."""


class RenderError(NodalGraphError, ValueError):
    """A picture or output file cannot be made: bad view, colours, or output path."""


class MeshWarning(UserWarning):
    """A mesh is usable but has a property the caller should know about."""


def first_indices(indices, limit: int = 5) -> str:
    """Format the first few offending indices of a defect for an error message.

    Parameters
    ----------
    indices : sequence of int
    limit : int
        How many to show; more are elided as "...".

    Returns
    -------
    str
        E.g. ``"[3, 7, 9, ...]"``.
    """
    items = [int(i) for i in list(indices)[:limit]]
    text = ", ".join(str(i) for i in items)
    return f"[{text}{', ...' if len(indices) > limit else ''}]"


def describe_value(value) -> str:
    """A short description of a received value for an error message.

    Parameters
    ----------
    value : object

    Returns
    -------
    str
        Its repr when short (``"2.5"``, ``"'2'"``, ``"None"``), an array's shape and dtype, or
        else its type (``"a dict"``): a message never holds a whole mesh's worth of numbers.
    """
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    text = repr(value)
    return text if len(text) <= 60 else f"a {type(value).__name__}"
