"""Clips from FBX and USD files with a skeleton and no mesh (Mixamo's animations "without
skin"), retargeted by joint name onto an open rig.

- FBX: tests/data/fbx/mixamo_clip.fbx (scripts/make_blender_fixtures.py, Blender): an
  armature scaled 0.01 with ``mixamorig:`` bones and an action, no mesh; its .npz holds
  Blender's bone world matrices at rest and at ``frames``.
- USD: a Skeleton and its SkelAnimation authored with pxr (usd_reference), with or
  without a SkelRoot above, with or without bindTransforms.

Each clip is held to its file's own evaluation (Blender's bones, pxr's joint
transforms), and the retargeted clip to the formula (tests.retarget_fixtures.reference)
on the mixamo fixture's character (mixamorig:Hips, Spine, Head).
"""

from __future__ import annotations

import numpy as np
import pytest
from fbx_reference import DATA, TOLERANCE, blender
from pxr import Usd, UsdSkel  # usd-core, a dependency: never skipped
from usd_reference import author, chain_spec, write_walk

from skeleton_core import load_rig
from skeleton_core.animation import retarget
from skeleton_core.io import load_skeleton_and_clips
from skeleton_core.io.fbx_format import read_fbx_skeleton
from skeleton_core.io.usd_format import read_usd_skeleton
from tests.retarget_fixtures import assert_pose_is, reference

CLIP_BONES = ("mixamorig:Hips", "mixamorig:Spine", "mixamorig:Head", "mixamorig:Tail")


def character():
    return load_rig(DATA / "mixamo.fbx").skeleton


# --- FBX ---------------------------------------------------------------------------------


def test_an_fbx_without_mesh_gives_its_bones_and_stack():
    source, (clip,) = load_skeleton_and_clips(DATA / "mixamo_clip.fbx")
    assert source.names == (*CLIP_BONES, "Armature")
    assert list(source.is_joint) == [True] * 4 + [False]  # the armature's node carries them
    np.testing.assert_allclose(source.rest_scales[4], 0.01, rtol=1e-6)
    assert clip.name == "Scene" and clip.num_joints == 5
    assert read_fbx_skeleton(DATA / "chain.fbx") is None  # a rig: read_fbx reads it


def test_the_fbx_clip_moves_the_bones_as_blenders_action():
    """Each bone's world transform at a frame is Blender's: the rest moved as Blender's
    bone moved, W_t = C B_t inv(B_r) inv(C) W_r (C: Blender world -> file)."""
    source, (clip,) = load_skeleton_and_clips(DATA / "mixamo_clip.fbx")
    ref = blender("mixamo_clip")
    c, rest = ref["C"], source.rest_world_transforms
    size = np.linalg.norm(np.ptp(rest[:4, :3, 3], axis=0))
    for k, frame in enumerate(ref["frames"]):
        world = source.world_transforms(clip.sample((frame - ref["frames"][0]) / ref["fps"]))
        for j, bone in enumerate(CLIP_BONES):
            moved = ref[f"anim_bones/{k}/{bone}"] @ np.linalg.inv(ref[f"bone_rest/{bone}"])
            expected = c @ moved @ np.linalg.inv(c) @ rest[j]
            assert np.abs(world[j, :3, 3] - expected[:3, 3]).max() <= TOLERANCE * size
            linear = world[j, :3, :3] / np.linalg.norm(world[j, :3, :3], axis=0)
            expected_linear = expected[:3, :3] / np.linalg.norm(expected[:3, :3], axis=0)
            np.testing.assert_allclose(linear, expected_linear, atol=1e-5)
    assert (
        np.ptp(source.world_transforms(clip.sample(clip.end))[:4, :3, 3] - rest[:4, :3, 3]) > 0.05
    )


def test_the_fbx_clip_retargets_onto_the_character_by_the_formula():
    """Both armatures are scaled 0.01: the translation ratio k is measured in their
    space, as retarget documents."""
    target = character()
    source, (clip,) = load_skeleton_and_clips(DATA / "mixamo_clip.fbx")
    retargeted, report = retarget(clip, source, target)
    named = {(source.names[s], target.names[t]) for s, t in report.pairs}
    assert named == {(f"mixamorig:{n}",) * 2 for n in ("Hips", "Spine", "Head")}
    assert report.line() == "matched 3 of 3 joints; unmatched in the clip: mixamorig:Tail"
    for t in np.linspace(clip.start - 0.1, clip.end + 0.1, 13):
        assert_pose_is(retargeted.sample(t), reference(clip, source, target, report.pairs, t))


# --- USD ---------------------------------------------------------------------------------


def usd_clip(path, skel_root: bool, bind: bool):
    write_walk(path, skel_root, bind)
    return load_skeleton_and_clips(path)


def pxr_locals(path, code: float) -> np.ndarray:
    """(J, 10) translation, rotation (x, y, z, w), scale of each joint at ``code``, as
    pxr's SkelAnimation query interpolates them."""
    stage = Usd.Stage.Open(str(path))
    skeleton = next(UsdSkel.Skeleton(p) for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton))
    query = UsdSkel.Cache().GetSkelQuery(skeleton).GetAnimQuery()
    translations, rotations, scales = query.ComputeJointLocalTransformComponents(code)
    quats = np.array([[*q.GetImaginary(), q.GetReal()] for q in rotations])
    return np.hstack([np.array(translations), quats, np.array(scales)])


@pytest.mark.parametrize(("skel_root", "bind"), [(False, True), (True, True), (False, False)])
def test_a_usd_skeleton_without_mesh_gives_its_joints_and_animation(tmp_path, skel_root, bind):
    path = tmp_path / "walk.usda"
    source, (clip,) = usd_clip(path, skel_root, bind)
    assert source.names == ("Skel", "Hips", "Spine", "Head", "Tail")
    assert list(source.is_joint) == [False] + [True] * 4
    assert clip.name == "Anim"
    for code in (-6.0, 0.0, 6.0, 12.0, 19.0, 24.0, 30.0):  # between samples and beyond
        pose = clip.sample(code / 24.0)
        expected = pxr_locals(path, code)
        np.testing.assert_allclose(pose.translations[1:], expected[:, :3], atol=1e-6)
        dots = np.abs(np.sum(pose.rotations[1:] * expected[:, 3:7], axis=1))
        np.testing.assert_allclose(dots, 1.0, atol=1e-6)  # float32 quaternions
        np.testing.assert_allclose(pose.scales[1:], expected[:, 7:], atol=1e-6)


def test_a_usd_rig_is_not_read_as_a_skeleton_only(tmp_path):
    author(tmp_path / "rig.usda", chain_spec())
    assert read_usd_skeleton(tmp_path / "rig.usda") is None


def test_a_usd_clip_retargets_onto_an_fbx_character_by_the_formula(tmp_path):
    """Metres onto centimetres: k (about 100) comes from the two rests' sizes."""
    target = character()
    source, (clip,) = usd_clip(tmp_path / "walk.usdc", skel_root=False, bind=True)
    retargeted, report = retarget(clip, source, target)
    assert report.line() == "matched 3 of 3 joints; unmatched in the clip: Tail"
    for t in np.linspace(-0.1, 1.1, 13):
        assert_pose_is(retargeted.sample(t), reference(clip, source, target, report.pairs, t))
    hips = target.joint_index("mixamorig:Hips")  # matched to the clip's "Hips" by name
    moved = retargeted.sample(1.0).translations[hips] - target.offsets[hips]
    assert 50 < np.linalg.norm(moved) / np.linalg.norm([0.4, 0.1, -0.2]) < 200
