"""An OpenGL-style matrix stack, as in the 6.837 starter code."""

from __future__ import annotations

import numpy as np


class MatrixStack:
    """Starts holding the identity; ``push(m)`` makes the new top ``top() @ m``."""

    def __init__(self) -> None:
        self._stack: list[np.ndarray] = [np.eye(4)]

    def push(self, matrix: np.ndarray) -> None:
        matrix = np.asarray(matrix, dtype=np.float64)
        if matrix.shape != (4, 4):
            raise ValueError(f"expected a 4x4 matrix, got shape {matrix.shape}")
        self._stack.append(self._stack[-1] @ matrix)

    def top(self) -> np.ndarray:
        """The current top (a copy: callers cannot change the stack through it)."""
        return self._stack[-1].copy()

    def pop(self) -> np.ndarray:
        if len(self._stack) == 1:
            raise IndexError("cannot pop the base identity of a MatrixStack")
        return self._stack.pop()

    def clear(self) -> None:
        del self._stack[1:]

    def __len__(self) -> int:
        """Number of pushed matrices above the base identity."""
        return len(self._stack) - 1
