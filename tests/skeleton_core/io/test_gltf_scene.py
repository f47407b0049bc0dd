"""The whole scene of a glTF file as one rig: every mesh node, skinned or rigid, held
to the plain whole-scene reference (tests/gltf_reference.SceneReference) at rest and
along every clip, morph weights included."""

from __future__ import annotations

import gltf_reference as gref
import numpy as np
import pytest
from conftest import GLTF_SAMPLES
from exporter_fixtures import rigid_parts, threejs_skins
from gltf_reference import strip_mesh
from scipy.spatial import cKDTree

from skeleton_core import Mesh, Rig, Skeleton, load_animations, load_rig
from skeleton_core.io import gltf_skins, read_gltf
from skeleton_core.io.gltf_container import GltfDocument
from skeleton_core.weights.diagnostics import bind_positions, diagnose

ROBOT = "RobotExpressive.glb"


def assert_scene_matches(path, times_per_clip: int = 4) -> tuple[int, int]:
    """Our rig against the reference at rest and at several times of every clip, to
    1e-6 of the rest diagonal, vertex by vertex and as point sets; (clips, checks)."""
    rig = load_rig(path)
    reference = gref.SceneReference(path)
    expected = reference.positions()
    assert expected.shape == (rig.num_vertices, 3)
    diagonal = float(np.linalg.norm(expected.max(axis=0) - expected.min(axis=0)))
    tolerance = 1e-6 * diagonal
    ours = rig.skin(rig.skeleton.rest_pose())
    np.testing.assert_allclose(ours, expected, atol=tolerance)
    clips = load_animations(path, rig)
    checks = 1
    for index, clip in enumerate(clips):
        for t in np.linspace(clip.start, clip.end, times_per_clip) + 0.013:
            expected = reference.positions(index, t)
            ours = rig.skin(clip.sample(t), morph_weights=clip.sample_morph_weights(t))
            np.testing.assert_allclose(ours, expected, atol=tolerance, err_msg=f"{clip.name} {t}")
            checks += 1
    # As point sets too: every point has its counterpart (what the order hides).
    distances, _ = cKDTree(expected).query(ours)
    assert distances.max() < tolerance
    return len(clips), checks


@pytest.mark.parametrize("per_joint", [False, True])
def test_one_skin_per_mesh_skins_as_the_spec_says(tmp_path, per_joint):
    path = threejs_skins(tmp_path / "three.glb", count=3, per_joint=per_joint)
    assert assert_scene_matches(path) == (1, 5)
    rig = load_rig(path)
    bindings = [n for n in rig.skeleton.names if "(skin" in n]
    if per_joint:
        # The last skin's matrices differ joint by joint from the first's: its j1 and
        # j2 get binding nodes (j0's happens to agree), children of those joints.
        assert bindings == ["j1 (skin 2)", "j2 (skin 2)"]
        for name in bindings:
            node = rig.skeleton.joint_index(name)
            parent = rig.skeleton.names[rig.skeleton.parents[node]]
            assert name.startswith(parent) and not rig.skeleton.is_joint[node]
            assert rig.source_nodes[node] == -1
            assert rig.weight_column(node).any(), "the binding node carries the skin's weight"
    else:
        assert bindings == [], "one offset per skin: the points move, the tree stays"
    skins = gltf_skins(path)
    assert [(s.index, s.num_vertices) for s in skins] == [(None, 60), (0, 20), (1, 20), (2, 20)]
    assert read_gltf(path, skin=1).num_vertices == 20


def test_rigid_parts_move_with_their_nodes(tmp_path):
    path = rigid_parts(tmp_path / "robot.glb")
    assert assert_scene_matches(path, times_per_clip=5) == (2, 11)
    rig = load_rig(path)
    skeleton = rig.skeleton
    names = skeleton.names
    # The skin's joints, then the rigid parts' nodes, their ancestors, and one root
    # above the armature and the pedestal; the node outside the scene is left out.
    assert names == ("j0", "j1", "j2", "Head", "Shoulder", "Belt", "Pedestal", "Armature", "scene")
    assert skeleton.is_joint.tolist() == [True] * 3 + [False] * 6
    assert rig.source_nodes[-1] == -1 and names[skeleton.root] == "scene"
    assert [p.name for p in rig.mesh.parts] == [
        "Column0/0",
        "Head/0",
        "Shoulder/0",
        "Belt/0",
        "Pedestal/0",
    ]
    for part in rig.mesh.parts[1:]:
        node = names.index(part.name.split("/")[0])
        rows = slice(part.vertex_start, part.vertex_stop)
        column = rig.weight_column(node)
        np.testing.assert_array_equal(column[rows], 1.0)
        assert column.sum() == part.vertex_stop - part.vertex_start, "and on nothing else"
        assert rig.top_weights(part.vertex_start) == [(node, 1.0)]
    assert rig.weights_report().ok
    (head,) = rig.morph_targets
    assert (head.start, head.stop) == (
        rig.mesh.parts[1].vertex_start,
        rig.mesh.parts[1].vertex_stop,
    )
    # A rigid part's points rest where its node puts them: bind positions agree.
    world = skeleton.rest_world_transforms
    np.testing.assert_allclose(bind_positions(rig)[3:7], world[3:7, :3, 3], atol=1e-9)


def test_only_the_chosen_skin_opens_with_skin_k(tmp_path):
    path = rigid_parts(tmp_path / "robot.glb")
    rig = read_gltf(path, skin=0)
    assert [p.name for p in rig.mesh.parts] == ["Column0/0"]
    assert rig.skeleton.names == ("j0", "j1", "j2", "Armature")


@pytest.mark.parametrize("sample", GLTF_SAMPLES)
def test_the_khronos_samples_whole(gltf_dir, sample):
    assert assert_scene_matches(gltf_dir / f"{sample}.gltf")[0] == 1


def test_robot_expressive_opens_whole(gltf_dir):
    path = gltf_dir / ROBOT
    rig = load_rig(path)
    assert rig.num_vertices == 7214
    assert len(rig.mesh.parts) == 19  # 4 skinned hands and 15 rigid parts
    assert len(rig.morph_targets) == 3  # the head's three parts
    assert assert_scene_matches(path, times_per_clip=3) == (14, 43)


def count_node_lookups(monkeypatch, path) -> int:
    """How many times the reader asks the document for its node array."""
    calls = []
    original = GltfDocument.items

    def counted(self, array):
        calls.append(array)
        return original(self, array)

    monkeypatch.setattr(GltfDocument, "items", counted)
    read_gltf(path)
    gltf_skins(path)
    monkeypatch.setattr(GltfDocument, "items", original)
    return calls.count("nodes")


def test_many_skins_load_without_a_scan_per_skin(tmp_path, monkeypatch):
    few = count_node_lookups(monkeypatch, threejs_skins(tmp_path / "few.glb", count=2))
    many = count_node_lookups(monkeypatch, threejs_skins(tmp_path / "many.glb", count=40))
    assert few == many, "the node array is looked up a fixed number of times"


def rigid_root_rig(root_is_joint: bool) -> Rig:
    """A mesh node at the root carrying a rigid part (weight 1 on it, one vertex far
    out) above a joint with a skinned strip."""
    skeleton = Skeleton(
        [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [-1, 0],
        ["Pedestal", "spine"],
        is_joint=[root_is_joint, True],
    )
    rigid = [[0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0], [0.05, 0.05, 0.1], [9.0, 0, 0]]
    strip = [[0, 1, 0], [0.2, 1, 0], [0, 2, 0], [0.2, 2, 0]]
    faces = [[0, 1, 2], [1, 2, 3], [0, 3, 4], [5, 6, 7], [6, 8, 7]]
    weights = np.zeros((9, 2))
    weights[:5, 0] = 1.0
    weights[5:, 1] = 1.0
    return Rig(skeleton, Mesh(rigid + strip, faces), weights)


def test_a_rigid_part_on_a_non_joint_node_is_no_weight_warning():
    kinds = {f.kind for f in diagnose(rigid_root_rig(root_is_joint=True))}
    assert "root-weight" in kinds, "on a joint, the root's weight is reported"
    rig = rigid_root_rig(root_is_joint=False)
    found = [f for f in diagnose(rig) if f.kind in ("root-weight", "distant-influence")]
    assert found == [], "a rigid part's weight 1 on its node is the file's, by design"
    assert rig.weighted_joints.tolist() == [True, True]


def test_skins_sharing_joints_through_a_third_are_one_skeleton(tmp_path):
    builder = gref.Builder()
    gref.chain_document(builder, joints=4)
    strip_mesh(builder)
    doc = builder.doc
    chain = doc["skins"][0]["joints"]
    doc["skins"] = [{"joints": chain[:2]}, {"joints": chain[3:]}, {"joints": chain[1:4]}]
    path = builder.write(tmp_path / "linked.gltf")
    assert [s.skeleton for s in gltf_skins(path)] == [None, 0, 0, 0]
    doc["skins"].pop()
    path = builder.write(tmp_path / "apart.gltf")
    assert [s.skeleton for s in gltf_skins(path)] == [None, 0, 1]
