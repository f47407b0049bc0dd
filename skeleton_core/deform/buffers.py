"""The one check of the (N, 3) float32 point buffers the kernels read and write."""

from __future__ import annotations

import numpy as np


def check_points(name: str, array: np.ndarray, rows: int, writable: bool = False) -> None:
    """Refuse anything but a C-contiguous (rows, 3) float32 array (writable if asked).

    The kernels check sizes, not shapes: this says plainly what was expected.
    """
    if (
        not isinstance(array, np.ndarray)
        or array.shape != (rows, 3)
        or array.dtype != np.float32
        or not array.flags.c_contiguous
        or (writable and not array.flags.writeable)
    ):
        raise ValueError(
            f"{name} must be a C-contiguous{' writable' if writable else ''} ({rows}, 3) "
            "float32 array, "
            f"got {getattr(array, 'shape', None)} {getattr(array, 'dtype', type(array))}"
        )
