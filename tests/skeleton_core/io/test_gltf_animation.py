"""glTF animations as clips, held to a plain reading of the files (scipy's Slerp for
LINEAR rotations, np.interp for LINEAR vectors, the spec's Hermite for CUBICSPLINE)."""

from __future__ import annotations

import json
import math

import gltf_reference as gref
import numpy as np
import pytest
from conftest import GLTF_SAMPLES
from gltf_reference import hermite, morph_file, strip_mesh, write
from scipy.spatial.transform import Rotation, Slerp

from skeleton_core import RigFormatError, load_animations, load_rig


def reference_channel(document, buffers, sampler, path, t):
    """One channel's value at time t, from the file's raw keys."""
    times = np.array(gref.accessor(document, buffers, sampler["input"]))[:, 0]
    values = np.array(gref.accessor(document, buffers, sampler["output"]))
    kind = sampler.get("interpolation", "LINEAR")
    t = min(max(t, times[0]), times[-1])
    if kind == "STEP":
        return values[max(i for i in range(len(times)) if times[i] <= t)]
    if kind == "CUBICSPLINE":
        value = hermite(times, values.reshape(len(times), 3, -1), t)
        return value / np.linalg.norm(value) if path == "rotation" else value
    if path == "rotation":
        if len(times) == 1:
            return values[0]
        return Slerp(times, Rotation.from_quat(values))([t]).as_quat()[0]
    return np.array([np.interp(t, times, values[:, c]) for c in range(values.shape[1])])


def animated_channels(document):
    animation = document["animations"][0]
    for channel in animation["channels"]:
        yield channel["target"], animation["samplers"][channel["sampler"]]


@pytest.mark.parametrize("sample", GLTF_SAMPLES)
def test_the_samples_clips_match_their_keys(gltf_dir, sample):
    path = gltf_dir / f"{sample}.gltf"
    rig = load_rig(path)
    (clip,) = load_animations(path, rig)
    document, buffers = gref.load(path)
    joint_of = {node: k for k, node in enumerate(rig.source_nodes)}
    times = np.linspace(clip.start - 0.1, clip.end + 0.1, 29)
    poses = clip.sample_many(times)
    field = {"translation": poses.translations, "rotation": poses.rotations, "scale": poses.scales}
    checked = 0
    for target, sampler in animated_channels(document):
        joint = joint_of[target["node"]]
        for k, t in enumerate(times):
            expected = reference_channel(document, buffers, sampler, target["path"], t)
            ours = field[target["path"]][k, joint]
            if target["path"] == "rotation":
                np.testing.assert_allclose(
                    Rotation.from_quat(ours).as_matrix(),
                    Rotation.from_quat(expected).as_matrix(),
                    atol=1e-6,
                )
            else:
                np.testing.assert_allclose(ours, expected, atol=1e-6)
            checked += 1
    assert checked == len(document["animations"][0]["channels"]) * len(times)


def test_a_sampled_frame_skins_as_the_spec_says(gltf_dir):
    path = gltf_dir / "RiggedFigure.gltf"
    rig = load_rig(path)
    (clip,) = load_animations(path, rig)
    document, buffers = gref.load(path)
    t = 0.4 * clip.duration + clip.start
    pose = clip.sample(t)
    locals_ = {}
    for target, sampler in animated_channels(document):
        node = document["nodes"][target["node"]]
        trs = locals_.setdefault(
            target["node"],
            {
                "translation": node.get("translation", [0, 0, 0]),
                "rotation": node.get("rotation", [0, 0, 0, 1]),
                "scale": node.get("scale", [1, 1, 1]),
            },
        )
        trs[target["path"]] = reference_channel(document, buffers, sampler, target["path"], t)
    matrices = {n: gref.local_matrix(trs) for n, trs in locals_.items()}
    expected = gref.skinned_positions(document, buffers, 0, locals_=matrices)
    scale = float(np.abs(expected).max())
    np.testing.assert_allclose(rig.skin(pose), expected, atol=2e-5 * scale)


def cubic_file(tmp_path):
    builder = gref.Builder()
    doc = gref.chain_document(builder, joints=3, carrier=True)
    strip_mesh(builder)
    rng = np.random.default_rng(0)
    times = np.array([0.5, 1.0, 2.0])
    keys = rng.normal(size=(3, 3, 4))
    keys[:, 1] /= np.linalg.norm(keys[:, 1], axis=1, keepdims=True)
    moves = np.array([[0, 0, 0], [0, 2, 0]], dtype=float)
    doc["animations"] = [
        {
            "name": "wave",
            "samplers": [
                {
                    "input": builder.accessor(times, 5126, "SCALAR"),
                    "output": builder.accessor(keys.reshape(-1, 4), 5126, "VEC4"),
                    "interpolation": "CUBICSPLINE",
                },
                {
                    "input": builder.accessor([0.0, 1.0], 5126, "SCALAR"),
                    "output": builder.accessor(moves, 5126, "VEC3"),
                    "interpolation": "STEP",
                },
                {
                    "input": builder.accessor([0.0], 5126, "SCALAR"),
                    "output": builder.accessor([[9.0, 9, 9]], 5126, "VEC3"),
                },
            ],
            "channels": [
                {"sampler": 0, "target": {"node": 2, "path": "rotation"}},
                {"sampler": 1, "target": {"node": 4, "path": "translation"}},  # the carrier
                {"sampler": 2, "target": {"node": 0, "path": "translation"}},  # the mesh node
                {"sampler": 2, "target": {"node": 1, "path": "weights"}},
            ],
        }
    ]
    return write(tmp_path, builder), times, keys


def test_cubic_splines_non_joint_nodes_and_foreign_channels(tmp_path):
    path, times, keys = cubic_file(tmp_path)
    rig = load_rig(path)
    (clip,) = load_animations(path, rig)
    assert clip.name == "wave" and (clip.start, clip.end) == (0.0, 2.0)
    assert len(clip.tracks) == 2  # the mesh node's and the morph weights' are ignored
    carrier = rig.skeleton.names.index("carrier")
    assert not rig.skeleton.is_joint[carrier]
    for t in np.linspace(0, 2.2, 12):
        pose = clip.sample(t)
        expected = hermite(times, keys, t)
        np.testing.assert_allclose(
            pose.rotations[1], expected / np.linalg.norm(expected), atol=1e-6
        )
        np.testing.assert_allclose(pose.translations[carrier], [0, 2 if t >= 1 else 0, 0])
    # The carrier's move carries the joints below it: skin as the spec says at t = 1.5.
    document, buffers = gref.load(path)
    t = 1.5
    rotation = hermite(times, keys, t)
    rotation /= np.linalg.norm(rotation)
    joint1 = dict(document["nodes"][2], rotation=rotation.tolist())
    carried = dict(document["nodes"][4], translation=[0.0, 2.0, 0.0])
    locals_ = {2: gref.local_matrix(joint1), 4: gref.local_matrix(carried)}
    expected = gref.skinned_positions(document, buffers, 0, locals_=locals_)
    np.testing.assert_allclose(rig.skin(clip.sample(t)), expected, atol=1e-5)
    assert np.abs(expected - gref.skinned_positions(document, buffers, 0)).max() > 1.0


def broken_animation(tmp_path, change):
    path, _, _ = cubic_file(tmp_path)
    document = json.loads(path.read_text())
    change(document)
    path.write_text(json.dumps(document))
    return path


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda d: d["animations"][0]["channels"][0].update(sampler=9),
            r"animations\[0\]\.channels\[0\]\.sampler: 9 is not a sampler",
        ),
        (
            lambda d: d["animations"][0]["samplers"][0].update(interpolation="BEZIER"),
            r"animations\[0\]\.samplers\[0\]\.interpolation: 'BEZIER'",
        ),
        (
            lambda d: d["animations"][0]["samplers"][0].update(interpolation="LINEAR"),
            r"samplers\[0\]\.output: rotation with 3 LINEAR keys needs 3 VEC4, got \(9, 4\)",
        ),
        (
            lambda d: d["animations"][0]["samplers"][1].update(
                input=d["animations"][0]["samplers"][2]["output"]
            ),
            r"samplers\[1\]\.input: key times must be SCALAR",
        ),
        (
            lambda d: d["animations"][0]["channels"].append(d["animations"][0]["channels"][0]),
            r"channels\[4\]: a second channel for node 2's rotation",
        ),
    ],
)
def test_bad_animations_name_the_json_location(tmp_path, change, message):
    path = broken_animation(tmp_path, change)
    rig = load_rig(path)
    with pytest.raises(RigFormatError, match=message):
        load_animations(path, rig)


def test_key_times_must_increase(tmp_path):
    builder = gref.Builder()
    doc = gref.chain_document(builder)
    strip_mesh(builder)
    doc["animations"] = [
        {
            "samplers": [
                {
                    "input": builder.accessor([0.0, 1.0, 1.0], 5126, "SCALAR"),
                    "output": builder.accessor(np.zeros((3, 3)), 5126, "VEC3"),
                }
            ],
            "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}}],
        }
    ]
    path = write(tmp_path, builder)
    with pytest.raises(
        RigFormatError,
        match=r"samplers\[0\]\.input: key times must be finite and increase strictly",
    ):
        load_animations(path, load_rig(path))


def test_a_6837_rig_has_no_glTF_clips(models_dir, gltf_dir):
    with pytest.raises(RigFormatError, match="not read from a glTF file"):
        load_animations(gltf_dir / "SimpleSkin.gltf", load_rig(models_dir / "Model1"))
    assert math.isfinite(
        load_animations(gltf_dir / "SimpleSkin.gltf", load_rig(gltf_dir / "SimpleSkin.gltf"))[
            0
        ].duration
    )


# --- morph targets driven by a weights channel ------------------------------------


def reference_weights(times, keys, interpolation, t) -> np.ndarray:
    """The spec's scalar interpolation of each target's weight at time t."""
    if interpolation == "CUBICSPLINE":
        return hermite(times, keys, t)
    values = keys[:, 0]
    if interpolation == "STEP":
        t = min(max(t, times[0]), times[-1])
        return values[max(i for i in range(len(times)) if times[i] <= t)]
    return np.array([np.interp(t, times, values[:, m]) for m in range(values.shape[1])])


@pytest.mark.parametrize("interpolation", ["STEP", "LINEAR", "CUBICSPLINE"])
@pytest.mark.parametrize("second_primitive", [False, True])
def test_weights_channels_drive_the_morph_targets(tmp_path, interpolation, second_primitive):
    path, times, keys = morph_file(tmp_path, interpolation, second_primitive)
    rig = load_rig(path)
    (clip,) = load_animations(path, rig)
    (targets,) = rig.morph_targets
    assert targets.node == 0 and (targets.start, targets.stop) == (0, rig.num_vertices)
    document, buffers = gref.load(path)
    assert clip.end == 1.5
    turns = Rotation.from_quat(
        [[0, 0, 0, 1.0], [0, 0, math.sin(math.pi / 6), math.cos(math.pi / 6)]]
    )
    for t in (-0.2, 0.0, 0.3, 0.5, 1.1, 1.5, 2.0):
        expected_weights = reference_weights(times, keys, interpolation, t)
        sampled = clip.sample_morph_weights(t)
        np.testing.assert_allclose(sampled[0], expected_weights, atol=1e-12)
        quaternion = Slerp([0.0, 1.5], turns)([min(max(t, 0.0), 1.5)]).as_quat()[0]
        local = gref.local_matrix({"translation": [0, 1, 0], "rotation": quaternion})
        expected = gref.skinned_positions(
            document, buffers, 0, locals_={2: local}, morph={0: expected_weights}
        )
        np.testing.assert_allclose(
            rig.skin(clip.sample(t), morph_weights=sampled), expected, atol=1e-5
        )


def test_without_morph_weights_the_defaults_stay(tmp_path):
    path, _, _ = morph_file(tmp_path, "LINEAR")
    rig = load_rig(path)
    document, buffers = gref.load(path)
    rest = rig.skeleton.rest_pose()
    np.testing.assert_allclose(
        rig.skin(rest), gref.skinned_positions(document, buffers, 0), atol=1e-6
    )
    np.testing.assert_array_equal(rig.skin(rest, morph_weights={0: [0.25, 0.0]}), rig.skin(rest))


def test_a_weights_channel_of_the_wrong_length_names_its_sampler(tmp_path):
    path, _, _ = morph_file(tmp_path, "LINEAR")
    document = json.loads(path.read_text())
    document["animations"][0]["samplers"][0]["output"] = document["animations"][0]["samplers"][1][
        "input"
    ]
    path.write_text(json.dumps(document))
    rig = load_rig(path)
    with pytest.raises(RigFormatError, match=r"animations\[0\]\.samplers\[0\]\.output"):
        load_animations(path, rig)
