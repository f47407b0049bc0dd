"""FBX anim stacks as Clips, against Blender's deformation at frames of its action and
against ufbx's own evaluation of the stack.

tests/data/fbx/{chain,model1_small,mixamo,prop,shapes}.fbx hold one stack each, baked by
Blender's exporter from an action of Bezier keys (scripts/make_blender_fixtures.py;
shapes.fbx keys a shape key's value too, a DeformPercent curve); their .npz hold
``fps``, ``frames`` (the first is the stack's start) and ``anim/<k>/<object>``,
Blender's evaluated world vertices at ``frames[k]`` (some frames lie between the
action's keys). model_sized.fbx has no stack.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fbx_reference import DATA, FIXTURES, TOLERANCE, blender, in_file_space, relative_error

from skeleton_core import RigFormatError, load_animations, load_rig

ANIMATED = FIXTURES
# Blender's keys (scripts/make_blender_fixtures.py): the last frame of each action.
LAST_FRAME = {"chain": 16, "model1_small": 16, "mixamo": 12, "prop": 16, "shapes": 16}


def clip_of(name: str):
    rig = load_rig(DATA / f"{name}.fbx")
    (clip,) = load_animations(DATA / f"{name}.fbx", rig)
    return rig, clip


@pytest.mark.parametrize("name", ANIMATED)
def test_one_stack_spans_the_scenes_frames(name):
    _rig, clip = clip_of(name)
    ref = blender(name)
    assert clip.name == "Scene"  # Blender names the stack after the scene
    assert clip.start == 0.0
    assert clip.duration == pytest.approx((LAST_FRAME[name] - ref["frames"][0]) / ref["fps"])


@pytest.mark.parametrize("name", ANIMATED)
def test_the_skin_follows_blenders_action(name):
    rig, clip = clip_of(name)
    ref = blender(name)
    errors = []
    for k, frame in enumerate(ref["frames"]):
        time = (frame - ref["frames"][0]) / ref["fps"]
        points = np.concatenate([ref[f"anim/{k}/{part.name}"] for part in rig.mesh.parts])
        skin = rig.skin(clip.sample(time), morph_weights=clip.sample_morph_weights(time))
        errors.append(relative_error(skin, in_file_space(points, ref["C"])))
    assert max(errors) <= TOLERANCE, errors


def test_the_props_move_with_their_nodes_in_the_clip():
    # Prop hangs from bone b2, which the action turns; Base from the armature's node
    rig, clip = clip_of("prop")
    ref = blender("prop")
    rest, last = rig.skin(rig.skeleton.rest_pose()), rig.skin(clip.sample(clip.end))
    size = np.linalg.norm(np.ptp(rest, axis=0))
    parts = {part.name: slice(part.vertex_start, part.vertex_stop) for part in rig.mesh.parts}
    assert np.linalg.norm(last[parts["Prop"]] - rest[parts["Prop"]], axis=1).min() > 0.1 * size
    np.testing.assert_allclose(last[parts["Base"]], rest[parts["Base"]], atol=1e-6 * size)
    k = len(ref["frames"]) - 1
    expected = in_file_space(ref[f"anim/{k}/Prop"], ref["C"])
    assert relative_error(last[parts["Prop"]], expected) <= TOLERANCE


def ufbx_locals(path: Path, nodes: list[int], times: np.ndarray) -> np.ndarray:
    """(T, N, 10) translation, rotation (x, y, z, w), scale of file ``nodes`` at
    ``times`` (seconds from the only stack's start), as ufbx evaluates them."""
    import ufbx

    scene = ufbx.load_file(os.fspath(path))
    keep: list = []  # wrappers alive until the scene is freed, as the reader does
    try:
        all_nodes = list(scene.nodes)
        (stack,) = keep_all(keep, scene.anim_stacks)
        anim = stack.anim
        keep.extend([*all_nodes, anim])
        out = np.empty((len(times), len(nodes), 10))
        for i, time in enumerate(times):
            for j, node in enumerate(nodes):
                transform = all_nodes[node].evaluate_transform(anim, stack.time_begin + time)
                keep.append(transform)
                parts = (transform.translation, transform.rotation, transform.scale)
                out[i, j] = np.concatenate([np.array(p, dtype=np.float64) for p in parts])
        return out
    finally:
        scene.free()
        keep.clear()


def keep_all(keep: list, items) -> list:
    found = list(items)
    keep.extend(found)
    return found


@pytest.mark.parametrize("name", ANIMATED)
def test_the_clip_is_ufbxs_evaluation_at_its_keys(name):
    rig, clip = clip_of(name)
    joints = sorted({t.joint for t in clip.tracks})
    assert joints  # the stack animates the rig
    times = np.unique(np.concatenate([t.times for t in clip.tracks]))
    expected = ufbx_locals(DATA / f"{name}.fbx", [rig.source_nodes[j] for j in joints], times)
    poses = clip.sample_many(times)
    np.testing.assert_allclose(poses.translations[:, joints], expected[..., :3], atol=1e-9)
    np.testing.assert_allclose(poses.scales[:, joints], expected[..., 7:], atol=1e-9)
    # q and -q are one rotation
    dots = np.abs(np.sum(poses.rotations[:, joints] * expected[..., 3:7], axis=-1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-9)


def test_a_keyed_shape_is_a_morph_track_of_ufbxs_weights():
    """Wave's weight in the clip is ufbx's evaluation of its channel at the keys; Bulge,
    keyed constant by Blender, stays 0.4."""
    _rig, clip = clip_of("shapes")
    (track,) = clip.morph_tracks
    assert track.target == 0 and track.interpolation == "LINEAR"
    expected = ufbx_channel_weights(DATA / "shapes.fbx", track.times)
    np.testing.assert_allclose(track.values, expected, atol=1e-9)
    assert np.ptp(track.values[:, 1]) == pytest.approx(1.0, abs=1e-6)  # Wave: 0 -> 1 -> 0.3
    np.testing.assert_allclose(track.values[:, 0], 0.4, atol=1e-7)


def ufbx_channel_weights(path: Path, times: np.ndarray) -> np.ndarray:
    """(T, C) each blend channel's weight at ``times`` (seconds from the only stack's
    start), ufbx's ``evaluate_blend_weight``."""
    import ufbx

    scene = ufbx.load_file(os.fspath(path))
    keep: list = []
    try:
        (stack,) = keep_all(keep, scene.anim_stacks)
        anim = stack.anim
        keep.append(anim)
        channels = []
        for node in keep_all(keep, scene.nodes):
            mesh = node.mesh
            keep.append(mesh)
            if mesh is not None:
                for deformer in keep_all(keep, mesh.blend_deformers):
                    channels.extend(keep_all(keep, deformer.channels))
        return np.array(
            [[c.evaluate_blend_weight(anim, stack.time_begin + t) for c in channels] for t in times]
        )
    finally:
        scene.free()
        keep.clear()


def test_a_file_without_stacks_has_no_clips():
    path = DATA / "model_sized.fbx"
    assert load_animations(path, load_rig(path)) == []


def test_the_rig_must_come_from_the_file(models_dir):
    with pytest.raises(RigFormatError, match="not read from an FBX file"):
        load_animations(DATA / "chain.fbx", load_rig(models_dir / "Model1"))
    with pytest.raises(RigFormatError, match="not read from this FBX file"):
        load_animations(DATA / "chain.fbx", load_rig(DATA / "prop.fbx"))


def test_several_files_in_one_process():
    for _ in range(3):
        for name in (*ANIMATED, "model_sized"):
            rig = load_rig(DATA / f"{name}.fbx")
            clips = load_animations(DATA / f"{name}.fbx", rig)
            for clip in clips:
                rig.skin(clip.sample(clip.end / 2))


def test_a_process_reading_animations_exits_cleanly():
    code = (
        "from skeleton_core import load_animations, load_rig\n"
        f"for name in {(*ANIMATED, 'model_sized')!r}:\n"
        f"    path = {str(DATA)!r} + '/' + name + '.fbx'\n"
        "    clips = load_animations(path, load_rig(path))\n"
        "    print(name, [c.name for c in clips])\n"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[3])}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    expected = [f"{name} ['Scene']" for name in ANIMATED]
    assert done.stdout.split("\n")[: len(ANIMATED) + 1] == [*expected, "model_sized []"]
