"""glTF 2.0 rigs, held to a plain reading of the specification (tests/gltf_reference.py)."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import gltf_reference as gref
import numpy as np
import pytest
import reference as ref
from conftest import GLTF_SAMPLES as SAMPLES
from gltf_reference import strip_mesh, write

from skeleton_core import RigFormatError, load_rig
from skeleton_core.io.gltf_format import gltf_skins
from skeleton_core.io.gltf_primitives import triangulate

FLOAT, UBYTE, USHORT, UINT, SHORT, BYTE = 5126, 5121, 5123, 5125, 5122, 5120


def node_of_joint(document: dict, rig) -> dict[int, int]:
    """Skeleton index -> node index, by the names the samples give (all unique)."""
    names = [n.get("name") or f"node {i}" for i, n in enumerate(document["nodes"])]
    return {k: names.index(name) for k, name in enumerate(rig.skeleton.names)}


def assert_close(ours: np.ndarray, expected: np.ndarray) -> None:
    scale = max(1.0, float(np.abs(expected).max()))
    np.testing.assert_allclose(ours, expected, atol=2e-5 * scale)


# --- the shared samples --------------------------------------------------------------


@pytest.mark.parametrize("sample", SAMPLES)
def test_the_samples_skin_at_rest_as_the_spec_says(gltf_dir, sample):
    path = gltf_dir / f"{sample}.gltf"
    rig = load_rig(path)
    document, buffers = gref.load(path)
    expected = gref.skinned_positions(document, buffers, 0)
    assert rig.num_vertices == len(expected)
    assert_close(rig.skin(rig.skeleton.rest_pose()), expected)
    assert_close(rig.skin(np.zeros((rig.num_joints, 3))), expected)


@pytest.mark.parametrize("sample", SAMPLES)
def test_the_samples_skin_posed_as_the_spec_says(gltf_dir, sample):
    path = gltf_dir / f"{sample}.gltf"
    rig = load_rig(path)
    document, buffers = gref.load(path)
    angles = np.random.default_rng(3).uniform(-1.0, 1.0, size=(rig.num_joints, 3))
    rotations = {}
    for k, node in node_of_joint(document, rig).items():
        spec = document["nodes"][node]
        if "matrix" in spec:
            m = np.array(spec["matrix"]).reshape(4, 4).T[:3, :3]
            rest = m / np.linalg.norm(m, axis=0)
        else:
            rest = gref.quaternion_matrix(spec.get("rotation", [0, 0, 0, 1]))
        rotations[node] = rest @ ref.euler_xyz(*angles[k])
    expected = gref.skinned_positions(document, buffers, 0, rotations)
    assert_close(rig.skin(angles), expected)


def test_non_joint_ancestors_are_in_the_skeleton_without_weights(gltf_dir):
    rig = load_rig(gltf_dir / "RiggedFigure.gltf")
    document, _ = gref.load(gltf_dir / "RiggedFigure.gltf")
    joints = document["skins"][0]["joints"]
    assert rig.skeleton.names[: len(joints)] == tuple(document["nodes"][j]["name"] for j in joints)
    assert rig.skeleton.names[len(joints) :] == ("Armature", "Z_UP")
    np.testing.assert_array_equal(rig.skeleton.is_joint, [True] * len(joints) + [False] * 2)
    weights = rig.weights.toarray()
    assert not weights[:, len(joints) :].any()
    assert rig.skeleton.names[rig.skeleton.root] == "Z_UP"


def test_unnamed_nodes_are_named_by_index(gltf_dir):
    rig = load_rig(gltf_dir / "SimpleSkin.gltf")
    assert rig.skeleton.names == ("node 1", "node 2")


# --- small files of our own ----------------------------------------------------------


def check_against_reference(path: Path, skin: int = 0, angles_seed: int | None = 1) -> None:
    rig = load_rig(path, skin=skin)
    document, buffers = gref.load(path)
    assert_close(
        rig.skin(rig.skeleton.rest_pose()), gref.skinned_positions(document, buffers, skin)
    )


def built(tmp_path: Path, carrier: bool = False, ibms: bool = True, glb: bool = False) -> Path:
    builder = gref.Builder()
    gref.chain_document(builder, carrier=carrier)
    strip_mesh(builder)
    if ibms:
        rng = np.random.default_rng(0)
        matrices = np.tile(np.eye(4), (3, 1, 1))
        matrices[:, :3, :3] += rng.uniform(-0.3, 0.3, size=(3, 3, 3))
        matrices[:, :3, 3] = rng.uniform(-1, 1, size=(3, 3))
        flat = np.swapaxes(matrices, 1, 2).reshape(3, 16)  # column-major
        builder.doc["skins"][0]["inverseBindMatrices"] = builder.accessor(flat, FLOAT, "MAT4")
    return write(tmp_path, builder, "rig.glb" if glb else "rig.gltf", glb=glb)


def test_a_small_rig_matches_the_reference(tmp_path):
    check_against_reference(built(tmp_path))


def test_a_glb_reads_like_its_gltf(tmp_path):
    text, binary = built(tmp_path), built(tmp_path, glb=True)
    np.testing.assert_array_equal(
        load_rig(binary).skin(np.zeros((3, 3))), load_rig(text).skin(np.zeros((3, 3)))
    )
    check_against_reference(binary)


def test_without_inverse_bind_matrices_they_are_the_identity(tmp_path):
    path = built(tmp_path, ibms=False)
    rig = load_rig(path)
    np.testing.assert_array_equal(rig.inverse_bind_matrices, np.tile(np.eye(4), (3, 1, 1)))
    check_against_reference(path)


def test_a_non_joint_node_between_joints_moves_them(tmp_path):
    path = built(tmp_path, carrier=True)
    rig = load_rig(path)
    assert rig.skeleton.names == ("j0", "j1", "j2", "carrier")
    np.testing.assert_array_equal(rig.skeleton.is_joint, [True, True, True, False])
    assert rig.skeleton.parents[1] == 3 and rig.skeleton.parents[3] == 0
    check_against_reference(path)


def test_the_mesh_nodes_own_transform_is_ignored(tmp_path):
    builder = gref.Builder()
    gref.chain_document(builder)
    strip_mesh(builder)
    plain = load_rig(write(tmp_path, builder, "a.gltf")).skin(np.zeros((3, 3)))
    builder.doc["nodes"][0]["translation"] = [5.0, 6.0, 7.0]
    moved = load_rig(write(tmp_path, builder, "b.gltf")).skin(np.zeros((3, 3)))
    np.testing.assert_array_equal(plain, moved)


def test_interleaved_attributes_are_read_through_their_stride(tmp_path):
    builder = gref.Builder()
    gref.chain_document(builder)
    doc = strip_mesh(builder)
    positions = np.array(gref.accessor(doc, [bytes(builder.blob)], 0), dtype=np.float32)
    normals = np.tile(np.float32([0, 0, 1]), (8, 1))
    interleaved = np.hstack([normals, positions]).astype("<f4").tobytes()
    view = builder.view(interleaved, stride=24, target=34962)
    builder.doc["accessors"][0].update(bufferView=view, byteOffset=12)
    builder.doc["accessors"].append(
        {"bufferView": view, "componentType": FLOAT, "count": 8, "type": "VEC3"}
    )
    path = write(tmp_path, builder)
    np.testing.assert_array_equal(load_rig(path).mesh.vertices, positions)
    check_against_reference(path)


def test_interleaved_joints_and_weights_are_read_through_their_stride(tmp_path):
    builder = gref.Builder()
    gref.chain_document(builder)
    doc = strip_mesh(builder)
    blob = [bytes(builder.blob)]
    joints = np.array(gref.accessor(doc, blob, 1), dtype=np.uint8)
    weights = np.array(gref.accessor(doc, blob, 2), dtype=np.float32)
    records = np.zeros(8, dtype=[("weights", "<f4", 4), ("joints", "u1", 4)])  # 20 bytes
    records["weights"], records["joints"] = weights, joints
    view = builder.view(records.tobytes(), stride=20, target=34962)
    doc["accessors"][1].update(bufferView=view, byteOffset=16)
    doc["accessors"][2].update(bufferView=view, byteOffset=0)
    path = write(tmp_path, builder)
    rig = load_rig(path)
    dense = np.zeros((8, 3))
    np.add.at(dense, (np.arange(8)[:, None], joints), weights)
    np.testing.assert_allclose(rig.weights.toarray(), dense)
    np.testing.assert_array_equal(rig.skin_weights.weights, weights)
    check_against_reference(path)


def test_a_padding_joint_beyond_the_skin_is_ignored(tmp_path):
    builder = gref.Builder()
    gref.chain_document(builder)
    doc = strip_mesh(builder)
    blob = [bytes(builder.blob)]
    joints = np.array(gref.accessor(doc, blob, 1), dtype=np.uint8)
    weights = np.array(gref.accessor(doc, blob, 2))
    joints[weights == 0] = 200  # zero weights: padding, whatever joint they name
    doc["accessors"][1] = doc["accessors"][builder.accessor(joints, UBYTE, "VEC4")]
    path = write(tmp_path, builder)
    rig = load_rig(path)
    assert rig.weights.shape == (8, 3) and rig.weights.nnz == np.count_nonzero(weights)
    check_against_reference(path)


def test_negative_indices_of_a_signed_type_are_refused(tmp_path):
    builder = gref.Builder()
    gref.chain_document(builder)
    doc = strip_mesh(builder)
    doc["meshes"][0]["primitives"][0]["indices"] = builder.accessor([0, 1, -3], BYTE, "SCALAR")
    path = write(tmp_path, builder)
    with pytest.raises(RigFormatError, match=r"primitives\[0\]\.indices: index -3 is negative"):
        load_rig(path)


@pytest.mark.parametrize("with_base", [True, False])
def test_sparse_positions_replace_their_elements(tmp_path, with_base):
    builder = gref.Builder()
    gref.chain_document(builder)
    strip_mesh(builder)
    position = builder.doc["accessors"][0]
    if not with_base:
        del position["bufferView"]
    replaced = np.float32([[9, 9, 9], [7, 7, 7]])
    position["sparse"] = {
        "count": 2,
        "indices": {
            "bufferView": builder.view(np.uint16([2, 5]).tobytes()),
            "componentType": USHORT,
        },
        "values": {"bufferView": builder.view(replaced.tobytes())},
    }
    path = write(tmp_path, builder)
    vertices = load_rig(path).mesh.vertices
    np.testing.assert_array_equal(vertices[[2, 5]], replaced)
    if not with_base:
        assert not np.delete(vertices, [2, 5], axis=0).any()
    check_against_reference(path)


def test_quantized_positions_and_weights_need_the_extension(tmp_path):
    builder = gref.Builder()
    gref.chain_document(builder)
    doc = strip_mesh(builder)
    blob = [bytes(builder.blob)]
    positions = np.array(gref.accessor(doc, blob, 0))
    weights = np.array(gref.accessor(doc, blob, 2))
    doc["accessors"][0] = doc["accessors"][
        builder.accessor(np.round(positions * 1000), SHORT, "VEC3")
    ]
    doc["accessors"][2] = doc["accessors"][
        builder.accessor(np.round(weights * 255), UBYTE, "VEC4", normalized=True)
    ]
    with pytest.raises(
        RigFormatError, match=r"POSITION: integer vertex data needs the KHR_mesh_quantization"
    ):
        load_rig(write(tmp_path, builder, "a.gltf"))
    doc["extensionsUsed"] = doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    path = write(tmp_path, builder, "b.gltf")
    rig = load_rig(path)
    np.testing.assert_array_equal(rig.mesh.vertices, np.round(positions * 1000))
    np.testing.assert_allclose(
        rig.weights.toarray()[:, :3].sum(axis=1), np.round(weights * 255).sum(axis=1) / 255
    )
    check_against_reference(path)


def test_normalised_integers_decode_as_the_spec_says(tmp_path):
    builder = gref.Builder()
    gref.chain_document(builder)
    doc = strip_mesh(builder)
    doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    signed = np.array([[-128, -127, 0], [127, 64, -1]] * 4)
    doc["accessors"][0] = doc["accessors"][builder.accessor(signed, BYTE, "VEC3", normalized=True)]
    vertices = load_rig(write(tmp_path, builder)).mesh.vertices
    # max(c / 127, -1): -128 clamps to -1.
    np.testing.assert_array_equal(vertices[:2], [[-1.0, -1.0, 0.0], [1.0, 64 / 127, -1 / 127]])


def test_strips_fans_and_unindexed_triangles():
    np.testing.assert_array_equal(triangulate(np.arange(6), 4), [[0, 1, 2], [3, 4, 5]])
    # Spec 3.7.2.1: strip triangle i is p_i, p_{i+(1+i%2)}, p_{i+(2-i%2)}.
    np.testing.assert_array_equal(triangulate(np.arange(5), 5), [[0, 1, 2], [1, 3, 2], [2, 3, 4]])
    # Fan triangle i is p_{i+1}, p_{i+2}, p_0.
    np.testing.assert_array_equal(triangulate(np.array([7, 1, 2, 3]), 6), [[1, 2, 7], [2, 3, 7]])


def test_a_strip_primitive_without_indices(tmp_path):
    builder = gref.Builder()
    gref.chain_document(builder)
    doc = strip_mesh(builder)
    primitive = doc["meshes"][0]["primitives"][0]
    del primitive["indices"]
    primitive["mode"] = 5
    rig = load_rig(write(tmp_path, builder))
    np.testing.assert_array_equal(rig.mesh.faces[:3], [[0, 1, 2], [1, 3, 2], [2, 3, 4]])
    assert len(rig.mesh.faces) == 6


def test_several_primitives_and_mesh_nodes_merge_with_their_parts(tmp_path):
    builder = gref.Builder()
    doc = gref.chain_document(builder)
    strip_mesh(builder)
    primitive = doc["meshes"][0]["primitives"][0]
    doc["meshes"][0]["primitives"].append(copy.deepcopy(primitive))
    doc["nodes"].append({"name": "second", "mesh": 0, "skin": 0})
    doc["scenes"][0]["nodes"].append(len(doc["nodes"]) - 1)
    path = write(tmp_path, builder)
    rig = load_rig(path)
    assert rig.num_vertices == 4 * 8
    assert [(p.vertex_start, p.face_start) for p in rig.mesh.parts] == [
        (0, 0),
        (8, 6),
        (16, 12),
        (24, 18),
    ]
    np.testing.assert_array_equal(rig.mesh.faces[6:12], rig.mesh.faces[:6] + 8)
    check_against_reference(path)


def test_all_joint_and_weight_sets_are_read(tmp_path):
    builder = gref.Builder()
    doc = gref.chain_document(builder)
    strip_mesh(builder)
    attributes = doc["meshes"][0]["primitives"][0]["attributes"]
    blob = [bytes(builder.blob)]
    weights = np.array(gref.accessor(doc, blob, attributes["WEIGHTS_0"]))
    attributes["WEIGHTS_0"] = builder.accessor(weights * 0.5, FLOAT, "VEC4")
    attributes["JOINTS_1"] = builder.accessor(np.tile([2, 0, 0, 0], (8, 1)), UBYTE, "VEC4")
    attributes["WEIGHTS_1"] = builder.accessor(np.tile([0.5, 0, 0, 0], (8, 1)), FLOAT, "VEC4")
    path = write(tmp_path, builder)
    rig = load_rig(path)
    joints = np.array(gref.accessor(doc, blob, attributes["JOINTS_0"]), dtype=int)
    expected = np.zeros((8, 3))
    for i in range(8):
        for c in range(4):
            expected[i, joints[i, c]] += 0.5 * weights[i, c]
    expected[:, 2] += 0.5  # the second set: half of every vertex on joint 2
    np.testing.assert_allclose(rig.weights.toarray(), expected)
    assert rig.weights_report().ok  # the second set completes every row to 1
    check_against_reference(path)


def test_default_morph_weights_apply_before_skinning(tmp_path):
    builder = gref.Builder()
    doc = gref.chain_document(builder)
    strip_mesh(builder)
    target = builder.accessor(np.tile([0.0, 0.0, 1.0], (8, 1)), FLOAT, "VEC3")
    doc["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": target}]
    doc["meshes"][0]["weights"] = [0.25]
    path = write(tmp_path, builder, "mesh.gltf")
    np.testing.assert_allclose(load_rig(path).mesh.vertices[:, 2], 0.25)
    check_against_reference(path)
    doc["nodes"][0]["weights"] = [0.75]  # the node's weights win
    path = write(tmp_path, builder, "node.gltf")
    np.testing.assert_allclose(load_rig(path).mesh.vertices[:, 2], 0.75)
    check_against_reference(path)


def test_a_node_matrix_is_decomposed_into_trs(tmp_path):
    builder = gref.Builder()
    doc = gref.chain_document(builder)
    strip_mesh(builder)
    node = doc["nodes"][2]
    angle = math.pi / 4
    matrix = np.eye(4)
    matrix[:3, :3] = ref.rot_z(angle) @ np.diag([2.0, 1.0, 0.5])
    matrix[:3, 3] = [0.0, 1.0, 0.0]
    del node["rotation"], node["translation"]
    node["matrix"] = matrix.T.ravel().tolist()
    path = write(tmp_path, builder)
    skeleton = load_rig(path).skeleton
    np.testing.assert_allclose(skeleton.rest_scales[1], [2.0, 1.0, 0.5])
    np.testing.assert_allclose(
        ref.quaternion_rotation(skeleton.rest_rotations[1]), ref.rot_z(angle), atol=1e-12
    )
    check_against_reference(path)
    matrix[0, 1] += 0.5  # shear
    node["matrix"] = matrix.T.ravel().tolist()
    with pytest.raises(RigFormatError, match=r"nodes\[2\]\.matrix: the matrix has shear"):
        load_rig(write(tmp_path, builder, "shear.gltf"))


def test_several_skins_default_to_the_largest(tmp_path):
    builder = gref.Builder()
    doc = gref.chain_document(builder)
    strip_mesh(builder)
    small = copy.deepcopy(doc["meshes"][0])
    small["primitives"][0]["indices"] = builder.accessor([0, 1, 2], USHORT, "SCALAR")
    small["primitives"][0]["attributes"]["POSITION"] = builder.accessor(np.eye(3), FLOAT, "VEC3")
    small["primitives"][0]["attributes"]["JOINTS_0"] = builder.accessor(
        np.zeros((3, 4)), UBYTE, "VEC4"
    )
    small["primitives"][0]["attributes"]["WEIGHTS_0"] = builder.accessor(
        np.tile([1.0, 0, 0, 0], (3, 1)), FLOAT, "VEC4"
    )
    doc["meshes"].insert(0, small)
    doc["nodes"][0]["mesh"] = 1
    doc["nodes"].append({"name": "small", "mesh": 0, "skin": 0})
    doc["skins"].insert(0, {"name": "little", "joints": [2]})
    for node in doc["nodes"]:
        if node.get("name") == "mesh":
            node["skin"] = 1
    path = write(tmp_path, builder)
    skins = gltf_skins(path)
    assert [(s.index, s.name, s.num_joints, s.num_vertices) for s in skins] == [
        (None, "the whole scene", 3, 8),  # node "small" is not in the scene
        (0, "little", 1, 3),
        (1, "skin 1", 3, 8),
    ]
    assert load_rig(path).num_vertices == 8
    assert load_rig(path, skin=0).num_vertices == 3
    with pytest.raises(RigFormatError, match="there is no skin 2: the file has 2"):
        load_rig(path, skin=2)


def test_duplicate_names_are_made_unique(tmp_path):
    builder = gref.Builder()
    doc = gref.chain_document(builder)
    strip_mesh(builder)
    for node in doc["nodes"][1:]:
        node["name"] = "bone"
    assert load_rig(write(tmp_path, builder)).skeleton.names == ("bone", "bone (2)", "bone (3)")


def test_an_external_buffer_inside_the_folder_is_read(tmp_path):
    builder = gref.Builder()
    gref.chain_document(builder)
    strip_mesh(builder)
    path = write(tmp_path, builder)
    document = json.loads(path.read_text())
    (tmp_path / "data dir").mkdir()
    (tmp_path / "data dir" / "rig.bin").write_bytes(bytes(builder.blob))
    document["buffers"][0]["uri"] = "data%20dir/rig.bin"
    path.write_text(json.dumps(document))
    check_against_reference(path)


# --- bad and hostile files ----------------------------------------------------------------


def broken(tmp_path: Path, change) -> Path:
    builder = gref.Builder()
    gref.chain_document(builder)
    strip_mesh(builder)
    path = write(tmp_path, builder)
    document = json.loads(path.read_text())
    change(document)
    path.write_text(json.dumps(document))
    return path


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda d: d.update(extensionsRequired=["KHR_draco_mesh_compression"]),
            r"extensionsRequired\[0\]: the extension 'KHR_draco_mesh_compression' is not supported",
        ),
        (lambda d: d.pop("skins"), r"nodes\[0\]\.skin: 0 is not an index of skins"),
        (lambda d: d["scenes"][0].update(nodes=[1]), "the scene has no mesh node"),
        (lambda d: d["scenes"][0].update(nodes=[9]), r"scenes\[0\]\.nodes\[0\]: 9 is not a node"),
        (
            lambda d: d["buffers"][0].update(uri="../secret.bin"),
            r"buffers\[0\]\.uri: '../secret.bin' leads outside",
        ),
        (
            lambda d: d["buffers"][0].update(uri="/etc/passwd"),
            r"buffers\[0\]\.uri: '/etc/passwd' is not a path relative",
        ),
        (
            lambda d: d["buffers"][0].update(uri="https://example.com/a.bin"),
            r"is not a path relative",
        ),
        (
            lambda d: d["buffers"][0].update(byteLength=10**12),
            r"buffers\[0\]: byteLength is 1000000000000, but it holds",
        ),
        (
            lambda d: d["accessors"][0].update(count=10**9),
            r"accessors\[0\]: bufferView 0 holds 96 bytes, accessor needs 12000000000",
        ),
        (
            lambda d: (
                d["accessors"][0].update(count=10**9, bufferView=0)
                or d["accessors"][0].pop("bufferView")
            ),
            r"accessors\[0\]: 1000000000 elements with no bufferView",
        ),
        (
            lambda d: d["accessors"][0].update(componentType=5124),
            r"accessors\[0\]\.componentType: 5124",
        ),
        (lambda d: d["bufferViews"][0].update(byteStride=3), r"bufferViews\[0\]\.byteStride: 3"),
        (lambda d: d["nodes"][3].update(children=[1]), "the node hierarchy has a cycle"),
        (
            lambda d: d["nodes"][0].update(children=[2]),
            r"nodes\[1\]\.children\[0\]: node 2 already has parent 0",
        ),
        (
            lambda d: d["skins"][0].update(joints=[1, 2, 2]),
            r"skins\[0\]\.joints: a node is listed twice",
        ),
        (
            lambda d: d["nodes"][1].update(rotation=[0, 0, 0, 2]),
            r"nodes\[1\]\.rotation: .* is not a unit quaternion",
        ),
        (lambda d: d["nodes"][1].update(scale=[1, 0, 1]), r"nodes\[1\]: scale .* has a zero"),
        (
            lambda d: d["nodes"][1].update(translation=[0, "x", 0]),
            r"nodes\[1\]\.translation: expected 3 finite float32 numbers",
        ),
        (  # a JSON integer too large even for a float64
            lambda d: d["nodes"][1].update(translation=[0, 10**400, 0]),
            r"nodes\[1\]\.translation: expected 3 finite float32 numbers",
        ),
        (
            lambda d: d["meshes"][0]["primitives"][0].update(mode=7),
            r"meshes\[0\]\.primitives\[0\]\.mode: mode 7 is not a glTF primitive mode",
        ),
        (
            lambda d: d["meshes"][0]["primitives"][0]["attributes"].pop("JOINTS_0"),
            r"needs JOINTS_0/WEIGHTS_0",
        ),
        (lambda d: d["asset"].update(version="1.0"), r"asset\.version: '1\.0' is not glTF 2\.x"),
        (lambda d: d.update(nodes=7), "nodes: expected list, got 7"),
        (
            lambda d: d["meshes"][0]["primitives"][0].update(indices=99),
            r"meshes\[0\]\.primitives\[0\]\.indices: 99 is not an index of accessors",
        ),
    ],
)
def test_bad_files_name_the_json_location(tmp_path, change, message):
    path = broken(tmp_path, change)
    with pytest.raises(RigFormatError, match=message) as error:
        load_rig(path)
    assert str(error.value).startswith(f"{path}: ")


def test_bad_values_in_the_buffers_are_refused(tmp_path):
    builder = gref.Builder()
    doc = gref.chain_document(builder)
    strip_mesh(builder)
    doc["accessors"][1] = doc["accessors"][
        builder.accessor(np.tile([0, 1, 9, 0], (8, 1)), UBYTE, "VEC4")
    ]
    weights = np.tile([0.5, 0.5, 0.5, 0.0], (8, 1))
    doc["accessors"][2] = doc["accessors"][builder.accessor(weights, FLOAT, "VEC4")]
    with pytest.raises(RigFormatError, match="joint index 9 is beyond the skin's 3 joints"):
        load_rig(write(tmp_path, builder, "a.gltf"))
    weights[0, 0] = -0.5
    doc["accessors"][1] = doc["accessors"][
        builder.accessor(np.tile([0, 1, 2, 0], (8, 1)), UBYTE, "VEC4")
    ]
    doc["accessors"][2] = doc["accessors"][builder.accessor(weights, FLOAT, "VEC4")]
    with pytest.raises(RigFormatError, match="weights must be finite and non-negative"):
        load_rig(write(tmp_path, builder, "b.gltf"))
    positions = np.zeros((8, 3))
    positions[3, 1] = np.nan
    doc["accessors"][0] = doc["accessors"][builder.accessor(positions, FLOAT, "VEC3")]
    doc["accessors"][0].pop("min"), doc["accessors"][0].pop("max")
    with pytest.raises(RigFormatError, match="POSITION: positions must be finite"):
        load_rig(write(tmp_path, builder, "c.gltf"))


@pytest.mark.parametrize(
    "data",
    [b"", b"glTF", b"glTF\x02\x00\x00\x00\xff\xff\xff\x7f" + b"\0" * 8, b"{", b"[]", b"\xff\xfe"],
)
def test_truncated_or_garbage_files_are_format_errors(tmp_path, data):
    path = tmp_path / "bad.glb"
    path.write_bytes(data)
    with pytest.raises(RigFormatError, match=str(path)):
        load_rig(path)


def test_points_and_lines_add_vertices_but_no_faces(tmp_path):
    builder = gref.Builder()
    doc = gref.chain_document(builder)
    strip_mesh(builder)
    points = copy.deepcopy(doc["meshes"][0]["primitives"][0])
    points["mode"] = 0
    del points["indices"]
    doc["meshes"][0]["primitives"].append(points)
    path = write(tmp_path, builder)
    rig = load_rig(path)
    assert rig.num_vertices == 16 and len(rig.mesh.faces) == 6
    assert rig.mesh.parts[1].face_start == rig.mesh.parts[1].face_stop == 6
    check_against_reference(path)


def test_byte_joint_indices_beyond_fifteen_skin_their_own_joint(tmp_path):
    builder = gref.Builder()
    doc = gref.chain_document(builder, joints=20)
    strip_mesh(builder)
    attributes = doc["meshes"][0]["primitives"][0]["attributes"]
    joints = np.tile([17, 18, 19, 0], (8, 1))
    attributes["JOINTS_0"] = builder.accessor(joints, UBYTE, "VEC4")
    path = write(tmp_path, builder)
    rig = load_rig(path)
    assert rig.skin_weights.layout == "fixed4"
    angles = np.zeros((rig.num_joints, 3))
    angles[18, 2] = 0.7  # moves joints 18 and 19 only
    document, buffers = gref.load(path)
    rotations = {19: ref.rot_z(0.7)}  # joint 18 is node 19 (node 0 is the mesh)
    assert_close(rig.skin(angles), gref.skinned_positions(document, buffers, 0, rotations))
