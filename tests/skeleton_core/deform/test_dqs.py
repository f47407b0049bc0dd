"""Dual quaternion skinning against a plain reference written from Kavan et al. 2008, and
the canonical two-joint cylinder: twisted, LBS collapses it and DQS does not."""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference as ref
from general_rigs import general_trees, random_case
from hypothesis import given, settings
from hypothesis import strategies as st
from tube_rigs import (
    AROUND,
    BEND,
    RADIUS,
    RIGS,
    TWIST,
    cylinder_rig,
    enclosed_volume,
    middle_ring_radii,
)

from skeleton_core import Influences, Mesh, Rig, Skeleton, load_rig
from skeleton_core.deform.rigid_parts import joint_dual_quaternions
from skeleton_core.model.skin_weights import FIXED_WIDTH

# --- random rigs (general_rigs.random_case) --------------------------------------------


def layout_of(most: int) -> str:
    return "fixed4" if most <= FIXED_WIDTH else "csr"


@pytest.mark.parametrize("most", [FIXED_WIDTH, 7])
@pytest.mark.parametrize(("rigid", "affine"), [(True, False), (False, False), (False, True)])
@settings(max_examples=25, deadline=None)
@given(tree=general_trees(min_joints=2, max_joints=8))
def test_dqs_matches_the_reference(most, rigid, affine, tree):
    rig, vertices, weights, matrices = random_case(tree, most, rigid, affine)
    if rig.skin_weights.max_influences > FIXED_WIDTH:
        assert rig.skin_weights.layout == "csr"
    else:
        assert rig.skin_weights.layout == "fixed4"
    ours = rig.skin(tree["angles"], method="dqs")
    expected = ref.dqs_skin(vertices, weights, matrices)
    scale = max(1.0, float(np.abs(expected).max()))
    np.testing.assert_allclose(ours, expected, rtol=0, atol=2e-5 * scale)
    np.testing.assert_array_equal(ours[0], [0.0, 0.0, 0.0])  # no weight: the origin
    # The rigid fast path is the one taken exactly when every matrix is rigid.
    _, stretch = joint_dual_quaternions(
        rig.skinning_matrices(rig.skeleton.world_transforms(tree["angles"]))
    )
    assert (stretch is None) == rigid


@pytest.mark.parametrize("most", [FIXED_WIDTH, 7])
@pytest.mark.parametrize("rigid", [True, False])
@settings(max_examples=10, deadline=None)
@given(tree=general_trees(min_joints=2, max_joints=8), picks=st.integers(0, 2**32 - 1))
def test_only_the_listed_rows_are_written(most, rigid, tree, picks):
    rig, vertices, _, _ = random_case(tree, most, rigid, affine=False)
    deformer = rig.deformer("dqs")
    matrices = rig.skinning_matrices(rig.skeleton.world_transforms(tree["angles"]))
    full = np.empty((len(vertices), 3), np.float32)
    deformer.deform(matrices, full)
    rows = np.random.default_rng(picks).choice(len(vertices), 7, replace=False)
    out = np.full((len(vertices), 3), 7.0, np.float32)
    deformer.deform(matrices, out, rows=rows)
    np.testing.assert_array_equal(out[rows], full[rows])
    others = np.setdiff1d(np.arange(len(vertices)), rows)
    assert np.all(out[others] == 7.0)


@pytest.mark.parametrize("kind", ["fixed4", "csr"])
@pytest.mark.parametrize("scaled", [False, True])
def test_a_vertex_without_weight_goes_to_the_origin(kind, scaled):
    joints = 6 if kind == "csr" else 2
    skeleton = Skeleton(np.eye(joints, 3), [-1, *range(joints - 1)])
    weights = np.zeros((2, joints))
    weights[1] = 1.0 / joints
    ibms = np.tile(np.diag([2.0, 1.0, 0.5, 1.0]), (joints, 1, 1)) if scaled else None
    mesh = Mesh([[1.0, 2.0, 3.0], [0.5, 0.5, 0.5]], np.zeros((0, 3), int))
    rig = Rig(skeleton, mesh, weights, inverse_bind_matrices=ibms)
    assert rig.skin_weights.layout == kind
    got = rig.skin(np.full((joints, 3), 0.7), method="dqs")
    assert np.all(np.isfinite(got))
    np.testing.assert_array_equal(got[0], [0.0, 0.0, 0.0])


def test_antipodal_quaternions_are_flipped_into_one_hemisphere():
    # Joint 0 turns -80 degrees about z, joint 1 (at the same place) a further -20: their
    # quaternions come out on opposite sides (w > 0 for -80, z > 0 for -100). Half of
    # each turns (1, 0, 0) by -90 degrees, to (0, -1, 0); without the flip the blend
    # would turn it by +90, to (0, 1, 0).
    skeleton = Skeleton(np.zeros((2, 3)), [-1, 0])
    rig = Rig(skeleton, Mesh([[1.0, 0.0, 0.0]], np.zeros((0, 3), int)), [[0.5, 0.5]])
    pose = np.radians([[0.0, 0.0, -80.0], [0.0, 0.0, -20.0]])
    dq, _ = joint_dual_quaternions(rig.skinning_matrices(rig.skeleton.world_transforms(pose)))
    assert dq[0, :4] @ dq[1, :4] < 0  # the case really is antipodal
    np.testing.assert_allclose(rig.skin(pose, method="dqs"), [[0.0, -1.0, 0.0]], atol=1e-6)


def pivot_sensitive_rig(weights) -> Rig:
    """Three joints at the origin turned 0, 160 and -120 degrees about z (world), one vertex
    at (1, 0, 0): joint 2's quaternion lies on joint 0's side in one sign and on joint 1's
    in the other, so the blend depends on which joint is the pivot."""
    skeleton = Skeleton(np.zeros((3, 3)), [-1, 0, 0])
    return Rig(skeleton, Mesh([[1.0, 0.0, 0.0]], np.zeros((0, 3), int)), weights)


PIVOT_POSE = np.radians([[0.0, 0.0, 0.0], [0.0, 0.0, 160.0], [0.0, 0.0, -120.0]])


def dqs_with_pivot(weights, pivot: int) -> np.ndarray:
    """The reference blend of the pivot rig's vertex, with the given pivot."""
    rig = pivot_sensitive_rig([weights])
    matrices = rig.skinning_matrices(rig.skeleton.world_transforms(PIVOT_POSE))
    reals = [ref.rotation_to_quaternion(m[:3, :3]) for m in matrices]  # no translation
    signs = ref.hemisphere_signs(reals, weights, pivot)
    q = sum(w * s * r for w, s, r in zip(weights, signs, reals, strict=True))
    return ref.quaternion_rotation(q / np.linalg.norm(q)) @ [1.0, 0.0, 0.0]


def test_a_tie_for_the_largest_weight_goes_to_the_lower_joint():
    weights = [0.4, 0.4, 0.2]
    lower, upper = dqs_with_pivot(weights, 0), dqs_with_pivot(weights, 1)
    assert np.abs(lower - upper).max() > 0.5  # the pivot matters here
    got = pivot_sensitive_rig([weights]).skin(PIVOT_POSE, method="dqs")[0]
    np.testing.assert_allclose(got, lower, atol=1e-6)


def test_the_pivot_sums_a_joint_listed_twice():
    # Joint 1 is listed twice (0.25 + 0.25): it outweighs joint 0's single 0.3.
    influences = Influences(np.array([[1, 1, 0, 2]]), np.array([[0.25, 0.25, 0.3, 0.2]]), 3)
    rig = pivot_sensitive_rig(influences)
    assert rig.skin_weights.layout == "fixed4"
    expected = dqs_with_pivot([0.3, 0.5, 0.2], 1)
    assert np.abs(expected - dqs_with_pivot([0.3, 0.5, 0.2], 0)).max() > 0.5
    np.testing.assert_allclose(rig.skin(PIVOT_POSE, method="dqs")[0], expected, atol=1e-6)


def test_one_influence_moves_rigidly_like_lbs():
    rig = RIGS["fixed4"]
    weights = np.zeros((rig.num_vertices, rig.num_joints))
    weights[np.arange(rig.num_vertices), rig.dominant_joints] = 1.0
    single = Rig(rig.skeleton, rig.mesh, weights)
    pose = np.random.default_rng(3).uniform(-1, 1, (rig.num_joints, 3))
    np.testing.assert_allclose(single.skin(pose, method="dqs"), single.skin(pose), atol=2e-6)


def test_model1_matches_the_reference(models_dir):
    rig = load_rig(models_dir / "Model1")
    assert rig.skin_weights.layout == "csr"
    angles = np.random.default_rng(11).uniform(-1.0, 1.0, size=(rig.num_joints, 3))
    dense = rig.skin_weights.to_csr().toarray()  # the float32 weights the kernel reads
    picks = np.random.default_rng(5).choice(rig.num_vertices, 300, replace=False)
    world = ref.world_transforms(rig.skeleton.offsets, rig.skeleton.parents, angles)
    bind = ref.world_transforms(
        rig.skeleton.offsets, rig.skeleton.parents, np.zeros((rig.num_joints, 3))
    )
    matrices = [w @ np.linalg.inv(b) for w, b in zip(world, bind, strict=True)]
    expected = ref.dqs_skin(rig.mesh.vertices[picks], dense[picks], matrices)
    got = rig.skin(angles, method="dqs")[picks]
    np.testing.assert_allclose(got, expected, rtol=0, atol=2e-6)
    assert np.abs(got - rig.skin(angles)[picks]).max() > 1e-3  # not LBS


# --- the canonical cylinder (tube_rigs.cylinder_rig) ---------------------------------


def test_the_cylinder_is_closed_and_outward():
    rig = cylinder_rig()
    polygon_area = 0.5 * AROUND * RADIUS**2 * math.sin(2 * math.pi / AROUND)
    volume = enclosed_volume(rig.rest_points, rig.mesh.faces)
    assert volume == pytest.approx(2.0 * polygon_area, rel=1e-6)
    edges = np.sort(rig.mesh.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)  # every edge between exactly two faces: closed


def test_twisted_half_a_turn_lbs_collapses_and_dqs_keeps_the_radius():
    rig = cylinder_rig()
    # LBS: p' = (p + R_180 p) / 2 lies on the axis.
    assert middle_ring_radii(rig.skin(TWIST)).max() < 0.01 * RADIUS
    # DQS: the blend of no turn and half a turn is a quarter turn about the same axis.
    radii = middle_ring_radii(rig.skin(TWIST, method="dqs"))
    np.testing.assert_allclose(radii, RADIUS, rtol=0.05)


def test_bent_a_quarter_turn_lbs_loses_volume_and_dqs_keeps_it():
    rig = cylinder_rig()
    rest = enclosed_volume(rig.rest_points, rig.mesh.faces)
    lbs = enclosed_volume(rig.skin(BEND), rig.mesh.faces) / rest
    dqs = enclosed_volume(rig.skin(BEND, method="dqs"), rig.mesh.faces) / rest
    assert 1.0 - lbs > 0.04  # the elbow's inside collapses
    assert abs(1.0 - dqs) < 0.01
