"""MatrixStack: OpenGL semantics, and a depth-first traversal that reproduces the FK."""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref
from general_rigs import shuffled_trees
from hypothesis import given

from skeleton_core import MatrixStack, Skeleton

A = ref.local_transform([1.0, 2.0, 3.0], [0.3, -0.2, 0.9])
B = ref.local_transform([-0.5, 0.0, 4.0], [1.1, 0.4, -0.7])


def test_starts_with_the_identity():
    np.testing.assert_array_equal(MatrixStack().top(), np.eye(4))


def test_push_right_multiplies_the_top():
    assert not np.allclose(A @ B, B @ A)  # the test needs non-commuting matrices
    stack = MatrixStack()
    stack.push(A)
    np.testing.assert_allclose(stack.top(), A, atol=1e-15)
    stack.push(B)
    np.testing.assert_allclose(stack.top(), A @ B, atol=1e-12)


def test_pop_restores_the_previous_top():
    stack = MatrixStack()
    stack.push(A)
    stack.push(B)
    stack.pop()
    np.testing.assert_allclose(stack.top(), A, atol=1e-15)
    stack.pop()
    np.testing.assert_array_equal(stack.top(), np.eye(4))


def test_popping_the_base_identity_raises():
    stack = MatrixStack()
    with pytest.raises(IndexError):
        stack.pop()
    stack.push(A)
    stack.pop()
    with pytest.raises(IndexError):
        stack.pop()
    np.testing.assert_array_equal(stack.top(), np.eye(4))


def test_clear_returns_to_the_identity_alone():
    stack = MatrixStack()
    for _ in range(3):
        stack.push(A)
    stack.clear()
    np.testing.assert_array_equal(stack.top(), np.eye(4))
    with pytest.raises(IndexError):
        stack.pop()
    stack.push(B)  # still usable after clear
    np.testing.assert_allclose(stack.top(), B, atol=1e-15)


def test_the_returned_top_cannot_change_the_stack():
    stack = MatrixStack()
    stack.push(A)
    top = stack.top()
    top[:] = 0.0
    np.testing.assert_allclose(stack.top(), A, atol=1e-15)


def test_push_rejects_a_non_4x4_matrix():
    stack = MatrixStack()
    with pytest.raises(ValueError):
        stack.push(np.eye(3))
    np.testing.assert_array_equal(stack.top(), np.eye(4))


def traverse(skel: Skeleton, angles: np.ndarray) -> np.ndarray:
    """Depth-first from the root: push L_j, record the top, recurse, pop on the way back."""
    stack = MatrixStack()
    found = np.full((len(skel.parents), 4, 4), np.nan)

    def visit(joint: int) -> None:
        stack.push(ref.local_transform(skel.offsets[joint], angles[joint]))
        found[joint] = stack.top()
        for child in skel.children[joint]:
            visit(child)
        stack.pop()

    visit(skel.root)
    np.testing.assert_array_equal(stack.top(), np.eye(4))  # balanced pushes and pops
    return found


@given(shuffled_trees(max_joints=16))
def test_depth_first_traversal_equals_world_transforms(tree):
    offsets, parents, angles = tree
    skel = Skeleton(offsets, parents)
    by_stack = traverse(skel, angles)
    assert not np.isnan(by_stack).any()  # every joint was visited
    np.testing.assert_allclose(skel.world_transforms(angles), by_stack, rtol=0, atol=1e-10)
