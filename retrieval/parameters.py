"""Parameters as JSON holds them: the one view in which the index stores a descriptor's
parameters and in which queries compare them with a descriptor's or a caller's."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = ["plain_value"]


def plain_value(value):
    """JSON's view of a parameter value, to compare and store parameters.

    Tuples and lists become lists, mappings dicts with string keys, NumPy scalars the Python
    numbers they hold (recursively); any other value is returned as it is.

    Parameters
    ----------
    value : object
        A parameter value, or a whole mapping of parameters.

    Returns
    -------
    object
        Equal to what ``json.loads(json.dumps(value))`` gives for a value JSON can hold.

    Examples
    --------
    >>> plain_value({"times": (0.1, np.float64(1.0)), 3: np.int64(4)})
    {'times': [0.1, 1.0], '3': 4}
    """
    if isinstance(value, tuple | list):
        return [plain_value(item) for item in value]
    if isinstance(value, Mapping):
        return {str(key): plain_value(item) for key, item in value.items()}
    if isinstance(value, np.generic):
        return value.item()
    return value
