"""A USD rig's SkelAnimations as Clips: at the time samples against Pixar's
BakeSkinning, between them against pxr's own joint transforms; the clips Blender wrote
(tests/data/usd/, scripts/make_blender_fixtures.py) at every time sample against
BakeSkinning and at Blender's frames against Blender's own deformation."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from fbx_reference import TOLERANCE as BLENDER_TOLERANCE
from fbx_reference import (
    USD_DATA,
    USD_FILES,
    blender,
    relative_error,
    usd_blender_points,
    weighted,
)
from pxr import Usd, UsdGeom, UsdSkel  # usd-core, a dependency: never skipped
from usd_reference import (
    TOLERANCE,
    animation,
    author,
    author_blender_layout,
    baked_points,
    baked_world_points,
    chain_spec,
    pxr_skinned_points,
)

from skeleton_core import RigFormatError, load_rig
from skeleton_core.io.usd_animation import read_usd_animations
from skeleton_core.io.usd_format import read_usd

SECONDS_PER_CODE = 1 / 24  # the stage's timeCodesPerSecond, by default


def pxr_joint_worlds(path, time: float) -> np.ndarray:
    """(J, 4, 4) column-vector world transforms of /Root/Skel's joints at ``time``."""
    stage = Usd.Stage.Open(str(path))
    query = UsdSkel.Cache().GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath("/Root/Skel")))
    worlds = query.ComputeJointWorldTransforms(UsdGeom.XformCache(time))
    return np.array(worlds).transpose(0, 2, 1)


def authored(tmp_path, **changes):
    spec = replace(chain_spec(root_scale=0.01), animation=animation(3), **changes)
    path = tmp_path / "animated.usda"
    author(path, spec)
    return path


def test_the_clip_at_the_samples_skins_as_bake_skinning(tmp_path):
    path = authored(tmp_path)
    rig = read_usd(path)
    (clip,) = read_usd_animations(path, rig)
    assert clip.name == "Anim"
    assert (clip.start, clip.end) == pytest.approx((1 * SECONDS_PER_CODE, 3 * SECONDS_PER_CODE))
    for time in (1.0, 2.0, 3.0):
        expected = baked_world_points(path, tmp_path, time)
        ours = rig.skin(clip.sample(time * SECONDS_PER_CODE)).astype(np.float64)
        diagonal = np.linalg.norm(np.ptp(expected, axis=0))
        assert np.max(np.linalg.norm(ours - expected, axis=1)) <= TOLERANCE * diagonal


@pytest.mark.parametrize("animated", [None, [2, 0]])
def test_between_samples_the_joints_move_as_pxr_interpolates(tmp_path, animated):
    # [2, 0]: the animation names two joints, in its own order; the knee stays at rest
    path = authored(tmp_path, animated=animated)
    rig = read_usd(path)
    (clip,) = read_usd_animations(path, rig)
    for time in (1.0, 1.5, 2.7, 3.0):
        ours = rig.skeleton.world_transforms(clip.sample(time * SECONDS_PER_CODE))[1:]
        expected = pxr_joint_worlds(path, time)
        assert np.max(np.abs(ours - expected)) <= 1e-6 * np.max(np.abs(expected[:, :3, 3]))


def shaped(tmp_path, animated: bool):
    """The scaled chain whose tube has a dense "bulge" and a sparse "tip" blend shape,
    a non-identity geomBindTransform, and (``animated``) weights for both, named in the
    other order than the mesh's."""
    spec = chain_spec(root_scale=0.01)
    mesh = spec.meshes[0]
    radial = mesh.points - [0.5, 0.0, 0.0]
    radial[:, 1] = 0.0
    tip = np.arange(len(mesh.points) - 6, len(mesh.points))
    mesh.blend_shapes = [
        ("bulge", 0.4 * radial, None),
        ("tip", np.tile([0.1, 0.5, -0.2], (len(tip), 1)), tip),
    ]
    geom_bind = np.eye(4)
    geom_bind[:3, :3] = np.diag([1.2, 0.9, 1.0])
    geom_bind[:3, 3] = [0.1, 0.0, -0.3]
    mesh.geom_bind = geom_bind
    if animated:
        spec.animation = animation(3)
        spec.shape_names = ["tip", "bulge"]
        spec.shape_weights = {1.0: [0.0, 1.0], 2.0: [0.8, 0.3], 3.0: [-0.5, 1.5]}
    path = tmp_path / f"shaped_{animated}.usda"
    author(path, spec)
    return path


def test_blend_shapes_and_their_weights_skin_as_bake_skinning(tmp_path):
    path = shaped(tmp_path, animated=False)
    rig = read_usd(path)
    (targets,) = rig.morph_targets
    assert targets.num_targets == 2 and not np.any(targets.default_weights)
    expected = baked_world_points(path, tmp_path, Usd.TimeCode.Default())
    ours = rig.skin(np.zeros((rig.num_joints, 3))).astype(np.float64)
    diagonal = np.linalg.norm(np.ptp(expected, axis=0))
    assert np.max(np.linalg.norm(ours - expected, axis=1)) <= TOLERANCE * diagonal

    path = shaped(tmp_path, animated=True)
    rig = read_usd(path)
    (clip,) = read_usd_animations(path, rig)
    for time in (1.0, 2.0, 3.0):
        expected = baked_world_points(path, tmp_path, time)
        seconds = time * SECONDS_PER_CODE
        morph = clip.sample_morph_weights(seconds)
        ours = rig.skin(clip.sample(seconds), morph_weights=morph).astype(np.float64)
        diagonal = np.linalg.norm(np.ptp(expected, axis=0))
        assert np.max(np.linalg.norm(ours - expected, axis=1)) <= TOLERANCE * diagonal, time


def blender_clip(name: str):
    """Blender's stage ``name``: its path, rig, only clip, and the clip's time codes
    (Blender writes a sample a frame, from the scene's first frame to its last)."""
    path = USD_DATA / USD_FILES[name]
    rig = read_usd(path)
    (clip,) = read_usd_animations(path, rig)
    stage = Usd.Stage.Open(str(path))
    codes = np.arange(stage.GetStartTimeCode(), stage.GetEndTimeCode() + 1)
    assert stage.GetTimeCodesPerSecond() == blender(name, USD_DATA)["fps"] == 24.0
    for track in clip.tracks:
        np.testing.assert_allclose(track.times, codes * SECONDS_PER_CODE, rtol=1e-12)
    return path, rig, clip, codes


@pytest.mark.parametrize("name", USD_FILES)
def test_blenders_clip_skins_as_bake_skinning_at_every_sample(tmp_path, name):
    path, rig, clip, codes = blender_clip(name)
    assert clip.end - clip.start == pytest.approx((len(codes) - 1) * SECONDS_PER_CODE)
    for code, baked in zip(codes, baked_points(path, tmp_path, codes.tolist()), strict=True):
        expected = np.concatenate([baked[part.name] for part in rig.mesh.parts])
        ours = rig.skin(clip.sample(code * SECONDS_PER_CODE)).astype(np.float64)
        diagonal = np.linalg.norm(np.ptp(expected, axis=0))
        assert np.max(np.linalg.norm(ours - expected, axis=1)) <= TOLERANCE * diagonal, code


# chain's leaf grows, which its stage cannot hold to 2e-5: see the test after this one
@pytest.mark.parametrize("name", [name for name in USD_FILES if name != "chain"])
def test_blenders_clip_skins_as_blender_at_its_frames(name):
    _path, rig, clip, _codes = blender_clip(name)
    ref, kept = blender(name, USD_DATA), weighted(rig, name)
    rest = rig.skin(rig.skeleton.rest_pose())
    errors = []
    for k, frame in enumerate(ref["frames"]):  # the stage's time code is Blender's frame
        ours = rig.skin(clip.sample(frame * SECONDS_PER_CODE))
        expected = usd_blender_points(rig, ref, f"anim/{k}")
        errors.append(relative_error(ours[kept], expected[kept]))
    assert max(errors) <= BLENDER_TOLERANCE, errors
    moved = np.linalg.norm(ours - rest, axis=1).max()
    assert moved > 0.05 * np.linalg.norm(np.ptp(rest, axis=0))  # the last frame is no rest


def test_blenders_chain_stage_keeps_its_growing_leafs_scale_to_half_precision():
    # UsdSkel's scales are half3 (11 significant bits), and Blender 5.0 writes no scale
    # sample at the action's first and last frames (the stage holds the next one's)
    path, rig, clip, codes = blender_clip("chain")
    stage = Usd.Stage.Open(str(path))  # kept: its prims expire with it
    action = "/root/Rig/Rig/RigAction"  # a prim path in the stage (allowed)
    scales = stage.GetPrimAtPath(action).GetAttribute("scales")
    assert str(scales.GetTypeName()) == "half3[]"
    assert scales.GetTimeSamples() == codes[1:-1].tolist()
    ref = blender("chain", USD_DATA)
    inside = [k for k, frame in enumerate(ref["frames"]) if codes[0] < frame < codes[-1]]
    assert len(inside) == 2
    for k in inside:
        ours = rig.skin(clip.sample(ref["frames"][k] * SECONDS_PER_CODE))
        error = np.abs(ours - usd_blender_points(rig, ref, f"anim/{k}")).max()
        # b2's scale (up to 1.3) rounded to half, over the 1.1 m its weights reach
        assert error <= 2**-11 * 1.3 * 1.1


def test_blenders_props_move_with_their_bone_in_the_clip():
    _path, rig, clip, codes = blender_clip("prop")
    parts = {part.name.split("/")[-1]: part for part in rig.mesh.parts}
    prop, base = (slice(parts[n].vertex_start, parts[n].vertex_stop) for n in ("Prop", "Base"))
    rest, last = rig.skin(rig.skeleton.rest_pose()), rig.skin(clip.sample(clip.end))
    size = np.linalg.norm(np.ptp(rest, axis=0))
    assert np.linalg.norm(last[prop] - rest[prop], axis=1).min() > 0.1 * size
    np.testing.assert_allclose(last[base], rest[base], atol=1e-6 * size)  # on the armature
    prop_node = rig.skeleton.names.index("Prop")
    assert {t.joint for t in clip.tracks if t.joint == prop_node} == {prop_node}
    assert rig.skeleton.names.index("Base") not in {t.joint for t in clip.tracks}
    assert len(codes) == 16


def test_a_stage_without_animation_has_no_clips(tmp_path):
    path = tmp_path / "still.usda"
    author(path, chain_spec())
    assert read_usd_animations(path, read_usd(path)) == []


def test_a_rig_not_read_from_usd_is_refused(tmp_path, models_dir):
    path = tmp_path / "still.usda"
    author(path, chain_spec())
    with pytest.raises(RigFormatError, match=r"still\.usda: the rig was not read from a USD"):
        read_usd_animations(path, load_rig(models_dir / "Model1"))


# --- Blender's layout: animated prims, props, several skeletons on one timeline ---


def test_blenders_layout_skins_and_moves_as_pxr_at_every_sample(tmp_path):
    path = tmp_path / "blender.usda"
    author_blender_layout(path)
    rig = read_usd(path)
    names = [part.name for part in rig.mesh.parts]
    assert sorted(names) == ["/Floor", "/Root/Head/Mesh", "/Root/Prop_1/Mesh", "/Root/Tube"]
    (clip,) = read_usd_animations(path, rig)  # one timeline, one clip
    assert clip.name == "Anim"
    # The rig is read at the start time code (the SkelRoot's xformOps have no default
    # value): at rest, it is what BakeSkinning makes of the stage without animation then.
    start = Usd.TimeCode(1.0)
    (expected_rest,) = baked_points(path, tmp_path, [start], animated=False)
    rest = rig.skin(rig.skeleton.rest_pose()).astype(np.float64)
    assert_parts_match(rig, rest, expected_rest, "rest")
    # Then every time sample of any prim, and one between (2.5 is the prop's sample).
    for code in (1.0, 2.0, 2.5, 3.0):
        (expected,) = baked_points(path, tmp_path, [Usd.TimeCode(code)])
        if code == 2.5:  # not a time code, which BakeSkinning bakes: UsdSkel's formula
            for mesh, skel in (
                ("/Root/Tube", "/Root/Skel"),
                ("/Root/Head/Mesh", "/Root/Head/Skel"),
            ):
                expected[mesh] = pxr_skinned_points(path, mesh, skel, Usd.TimeCode(code))
        ours = rig.skin(clip.sample(code * SECONDS_PER_CODE)).astype(np.float64)
        assert_parts_match(rig, ours, expected, code)


def assert_parts_match(rig, ours: np.ndarray, expected: dict[str, np.ndarray], label) -> None:
    every = np.concatenate([expected[part.name] for part in rig.mesh.parts])
    diagonal = np.linalg.norm(np.ptp(every, axis=0))
    for part in rig.mesh.parts:
        got = ours[part.vertex_start : part.vertex_stop]
        error = np.max(np.linalg.norm(got - expected[part.name], axis=1)) / diagonal
        assert error <= TOLERANCE, (part.name, error, label)
