"""The deformer seam: Rig.skin and PosedMesh reach every method through DEFORMERS."""

from __future__ import annotations

import numpy as np
import pytest

from skeleton_core import DEFORMERS, Deformer, Mesh, PosedMesh, Rig, Skeleton
from skeleton_core.deform import deformer_class


class RigidToFirstJoint(Deformer):
    """A toy method: every vertex moves rigidly with its first joint (no blending)."""

    name = "rigid"
    bound = 0

    def __init__(self, rest_points, faces, weights) -> None:
        super().__init__(rest_points, faces, weights)
        RigidToFirstJoint.bound += 1
        self.first_joint = weights.table_offsets.reshape(len(rest_points), -1)[:, 0] // 16

    def deform(self, skinning_matrices, out, rows=None) -> None:
        rows = np.arange(len(out)) if rows is None else rows
        matrices = skinning_matrices[self.first_joint[rows]]
        points = self.rest_points[rows]
        out[rows] = np.einsum("kij,kj->ki", matrices[:, :3, :3], points) + matrices[:, :3, 3]


@pytest.fixture
def registered(monkeypatch):
    monkeypatch.setitem(DEFORMERS, "rigid", "test_deform:RigidToFirstJoint")  # one line
    RigidToFirstJoint.bound = 0


def two_joint_rig() -> Rig:
    skeleton = Skeleton([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [-1, 0])
    vertices = np.array([[0.5, 0, 0], [1.5, 0, 0], [1.5, 1, 0]], dtype=float)
    weights = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 1.0]])
    return Rig(skeleton, Mesh(vertices, [[0, 1, 2]]), weights)


def test_lbs_is_the_default_of_the_built_in_methods():
    assert list(DEFORMERS) == ["lbs", "dqs", "cor"]
    rig = two_joint_rig()
    pose = np.zeros((2, 3))
    pose[0, 2] = np.pi / 2
    np.testing.assert_array_equal(rig.skin(pose), rig.skin(pose, method="lbs"))
    assert rig.deformer() is rig.deformer("lbs")  # bound once


def test_an_unknown_method_names_the_known_ones():
    known = "known: 'lbs', 'dqs', 'cor'"
    with pytest.raises(ValueError, match=rf"unknown skinning method 'sbl'; {known}"):
        two_joint_rig().skin(np.zeros((2, 3)), method="sbl")
    with pytest.raises(ValueError, match=known):
        deformer_class("")


def test_a_registered_method_is_used_by_rig_skin_and_posed_mesh(registered):
    rig = two_joint_rig()
    pose = np.zeros((2, 3))
    pose[0, 2] = np.pi / 2  # a quarter turn about z at the root: (x, y) -> (-y, x)
    pose[1, 2] = np.pi / 2  # and another at joint 1, which sits at (0, 1, 0) after it
    skinned = rig.skin(pose, method="rigid")
    # Vertex 0 turns with the root. Vertices 1 and 2 keep their offsets (0.5, 0) and
    # (0.5, 1) from joint 1, turned by half a turn, about joint 1's new place (0, 1).
    np.testing.assert_allclose(skinned, [[0, 0.5, 0], [-0.5, 1, 0], [-0.5, 0, 0]], atol=1e-6)

    points = np.empty((3, 3), np.float32)
    normals = np.empty((3, 3), np.float32)
    posed = PosedMesh(rig, points, normals, method="rigid")
    posed.update(rig.skeleton.world_transforms(pose))
    np.testing.assert_array_equal(points, skinned)
    assert RigidToFirstJoint.bound == 1  # the rig bound the method once for both


def test_rig_internals_are_reached_only_through_public_names():
    rig = two_joint_rig()
    assert not rig.rest_points.flags.writeable
    assert not rig.inverse_bind_matrices.flags.writeable
    assert rig.skin_weights.shape == (3, 2)
