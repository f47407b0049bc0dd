"""write_glb: skinned binary glTF 2.0, checked by the Khronos validator and by reading the
file back here with pygltflib and numpy, skinning it by the spec's formula from its own
nodes (not through our glTF reader; one test also reads it back with read_gltf).

The validator is the npm package gltf-validator, which `make test` installs into the venv
(.venv/node_modules); scripts/validate_gltf.mjs runs it. Without it these tests fail.
"""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pygltflib
import pytest
import reference as ref
from conftest import PROJECT_ROOT

from skeleton_core import Mesh, MeshPart, Pose, Rig, Skeleton, load_rig, write_glb
from skeleton_core.io import files, load_animations, read_gltf

VALIDATOR_SCRIPT = PROJECT_ROOT / "scripts" / "validate_gltf.mjs"
VALIDATOR_PREFIX = Path(sys.prefix)  # where `make test` installs it: .venv/node_modules

ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT, FLOAT = 5121, 5123, 5125, 5126
DTYPES = {5120: "i1", UNSIGNED_BYTE: "u1", 5122: "<i2", UNSIGNED_SHORT: "<u2"}
DTYPES |= {UNSIGNED_INT: "<u4", FLOAT: "<f4"}
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


# --- the validator --------------------------------------------------------------------


@pytest.fixture(scope="session")
def validate():
    """``validate(path)``: the validator's JSON report of a file. Fails, never skips,
    when Node.js or the validator is missing."""
    node = shutil.which("node")
    package = VALIDATOR_PREFIX / "node_modules" / "gltf-validator" / "package.json"
    if node is None or not package.is_file():
        pytest.fail(
            f"the Khronos glTF validator is missing (node: {node}; {package}): run `make test`, "
            f"which installs it, or `npm install --prefix {VALIDATOR_PREFIX} gltf-validator`",
            pytrace=False,
        )

    def run(path: Path) -> dict:
        done = subprocess.run(
            [node, str(VALIDATOR_SCRIPT), str(path)],
            capture_output=True,
            text=True,
            env={**os.environ, "GLTF_VALIDATOR_PREFIX": str(VALIDATOR_PREFIX)},
            timeout=300,
            check=False,
        )
        assert done.returncode in (0, 1), done.stderr
        report = json.loads(done.stdout)
        assert (done.returncode == 1) == (report["issues"]["numErrors"] > 0)
        return report

    return run


def issue_codes(report: dict) -> Counter:
    return Counter((m["code"], m["severity"]) for m in report["issues"]["messages"])


def assert_valid(report: dict, warnings_allowed: bool = False) -> None:
    issues = report["issues"]
    assert issues["numErrors"] == 0, issue_codes(report)
    if not warnings_allowed:
        assert issues["numWarnings"] == 0, issue_codes(report)


# --- reading the file back: pygltflib for the JSON, numpy for the accessors -------------


class GlbFile:
    """A written .glb as pygltflib sees it, with a plain accessor decoder."""

    def __init__(self, path: Path) -> None:
        self.gltf = pygltflib.GLTF2.load_binary(str(path))
        self.blob = self.gltf.binary_blob()

    def accessor(self, index: int) -> np.ndarray:
        """(count, width) array of accessor ``index`` (no sparse, no normalisation:
        write_glb uses neither)."""
        spec = self.gltf.accessors[index]
        assert spec.sparse is None and not spec.normalized
        view = self.gltf.bufferViews[spec.bufferView]
        dtype = np.dtype(DTYPES[spec.componentType])
        width = WIDTHS[spec.type]
        stride = view.byteStride or dtype.itemsize * width
        start = (view.byteOffset or 0) + (spec.byteOffset or 0)
        end = start + (spec.count - 1) * stride + dtype.itemsize * width
        assert end <= (view.byteOffset or 0) + view.byteLength <= len(self.blob)
        return np.ndarray(
            (spec.count, width), dtype, self.blob, start, strides=(stride, dtype.itemsize)
        ).copy()

    @property
    def mesh_node(self) -> pygltflib.Node:
        (node,) = [n for n in self.gltf.nodes if n.mesh is not None]
        return node

    @property
    def skin(self) -> pygltflib.Skin:
        (skin,) = self.gltf.skins
        return skin

    def node_trs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every node's (translation, rotation, scale), the spec's defaults filled in."""
        nodes = self.gltf.nodes
        assert all(n.matrix is None for n in nodes)
        t = np.array([n.translation or [0.0, 0.0, 0.0] for n in nodes], dtype=float)
        q = np.array([n.rotation or [0.0, 0.0, 0.0, 1.0] for n in nodes], dtype=float)
        s = np.array([n.scale or [1.0, 1.0, 1.0] for n in nodes], dtype=float)
        return t, q, s

    def parents(self) -> list[int]:
        parents = [-1] * len(self.gltf.nodes)
        for index, node in enumerate(self.gltf.nodes):
            for child in node.children or []:
                assert parents[child] == -1, f"node {child} has two parents"
                parents[child] = index
        return parents

    def global_transforms(self) -> np.ndarray:
        """G of every node from its TRS: (nodes, 4, 4)."""
        t, q, s = self.node_trs()
        return ref.trs_world_transforms(
            t, [ref.quaternion_rotation(r) for r in q], s, self.parents()
        )

    def inverse_bind_matrices(self) -> np.ndarray:
        flat = self.accessor(self.skin.inverseBindMatrices).astype(float)
        return flat.reshape(-1, 4, 4).transpose(0, 2, 1)  # column-major

    def primitive_weights(self, primitive) -> np.ndarray:
        """(n, skin joints) weights of one primitive, every set added up."""
        attributes = primitive.attributes
        count = self.gltf.accessors[attributes.POSITION].count
        dense = np.zeros((count, len(self.skin.joints)))
        for s in range(self.num_sets(primitive)):
            joints = self.accessor(getattr(attributes, f"JOINTS_{s}"))
            weights = self.accessor(getattr(attributes, f"WEIGHTS_{s}")).astype(float)
            rows = np.repeat(np.arange(count), 4)
            np.add.at(dense, (rows, joints.ravel().astype(int)), weights.ravel())
        return dense

    def num_sets(self, primitive) -> int:
        given = {k for k, v in json.loads(primitive.attributes.to_json()).items() if v is not None}
        sets = sum(1 for key in given if key.startswith("JOINTS_"))
        assert {f"JOINTS_{s}" for s in range(sets)} == {k for k in given if "JOINTS_" in k}
        assert {f"WEIGHTS_{s}" for s in range(sets)} == {k for k in given if "WEIGHTS_" in k}
        return sets

    def primitives(self) -> list:
        return self.gltf.meshes[self.mesh_node.mesh].primitives

    def positions(self) -> np.ndarray:
        return np.concatenate([self.accessor(p.attributes.POSITION) for p in self.primitives()])

    def weights(self) -> np.ndarray:
        """(N, skin joints) weights of all primitives, in order."""
        return np.concatenate([self.primitive_weights(p) for p in self.primitives()])

    def skinned_positions(self) -> np.ndarray:
        """sum_j w_j * G_joint_j * IBM_j * v for every vertex, by the spec, in float64."""
        world = self.global_transforms()
        matrices = [
            world[node] @ ibm
            for node, ibm in zip(self.skin.joints, self.inverse_bind_matrices(), strict=True)
        ]
        return ref.skin_with_matrices(self.positions(), self.weights(), matrices)


def read_back(path: Path) -> GlbFile:
    return GlbFile(path)


def assert_skins_like(glb: GlbFile, rig: Rig, pose) -> None:
    expected = rig.skin(rig.skeleton.rest_pose() if pose is None else pose).astype(float)
    assert_close_skins(glb.skinned_positions(), expected)


# --- rigs and poses -------------------------------------------------------------------


def euler_pose(rig: Rig, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.2, 1.2, (rig.num_joints, 3))


def trs_pose(rig: Rig, seed: int = 0) -> Pose:
    """A Pose that moves, rotates and scales every joint."""
    rng = np.random.default_rng(seed)
    skeleton = rig.skeleton
    rotations = skeleton.pose_from_euler(euler_pose(rig, seed)).rotations
    translations = skeleton.offsets + rng.uniform(-0.2, 0.2, skeleton.offsets.shape)
    scales = skeleton.rest_scales * rng.uniform(0.6, 1.5, skeleton.rest_scales.shape)
    return Pose(rotations, translations, scales)


POSES = {"rest": lambda rig: None, "euler": euler_pose, "trs": trs_pose}


def normalized_rows(rng: np.random.Generator, count: int, joints: int, most: int) -> np.ndarray:
    """(count, joints) weights, 1..most influences per row, rows summing to 1."""
    weights = np.zeros((count, joints))
    for row in weights:
        chosen = rng.choice(joints, size=rng.integers(1, most + 1), replace=False)
        row[chosen] = rng.uniform(0.05, 1.0, len(chosen))
    return weights / weights.sum(axis=1, keepdims=True)


def random_faces(rng: np.random.Generator, start: int, stop: int, count: int) -> np.ndarray:
    return np.array([rng.choice(np.arange(start, stop), 3, replace=False) for _ in range(count)])


def general_rig(sparse: bool = False) -> Rig:
    """Rest rotations, non-uniform (one mirrored) rest scales, parents listed after their
    children, affine inverse bind matrices that are not the rest pose's, two mesh parts
    and up to 7 influences per vertex."""
    rng = np.random.default_rng(7)
    parents = [3, -1, 1, 1, 0, 2, 7, 4]
    count = len(parents)
    rotations = rng.normal(size=(count, 4))
    rotations /= np.linalg.norm(rotations, axis=1, keepdims=True)
    scales = rng.uniform(0.5, 2.0, (count, 3))
    scales[2, 1] *= -1.0
    skeleton = Skeleton(
        rng.uniform(-1, 1, (count, 3)),
        parents,
        [f"bone {j}" for j in range(count)],
        rest_rotations=rotations,
        rest_scales=scales,
    )
    vertices = rng.uniform(-2, 2, (70, 3))
    faces = np.concatenate([random_faces(rng, 0, 40, 50), random_faces(rng, 40, 70, 30)])
    parts = [MeshPart("body", 0, 40, 0, 50), MeshPart("hat", 40, 70, 50, 80)]
    weights = normalized_rows(rng, 70, count, 7)
    shear = np.tile(np.eye(4), (count, 1, 1))
    shear[:, :3, :3] += rng.uniform(-0.3, 0.3, (count, 3, 3))
    shear[:, :3, 3] = rng.uniform(-0.5, 0.5, (count, 3))
    ibms = shear @ np.linalg.inv(skeleton.rest_world_transforms)
    ibms[:, 3] = [0.0, 0.0, 0.0, 1.0]
    if sparse:
        import scipy.sparse

        weights = scipy.sparse.csr_array(weights)
    return Rig(
        skeleton, Mesh(vertices, faces, parts), weights, "general", inverse_bind_matrices=ibms
    )


def carrier_rig() -> Rig:
    """A non-joint root node (a glTF ancestor of the skin's joints) over two joints."""
    skeleton = Skeleton(
        [[1.0, 2.0, 3.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]],
        [-1, 0, 0],
        ["carrier", "left", "right"],
        rest_rotations=[[0.0, 0.0, np.sin(0.4), np.cos(0.4)], [0, 0, 0, 1], [0, 0, 0, 1]],
        is_joint=[False, True, True],
    )
    vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]]
    weights = np.zeros((5, 3))
    weights[:, 1:] = [[1.0, 0.0], [0.0, 1.0], [0.5, 0.5], [0.25, 0.75], [0.0, 1.0]]
    return Rig(skeleton, Mesh(vertices, [[0, 1, 2], [1, 3, 2], [1, 4, 3]]), weights, "carrier")


def chain_rig(count: int) -> Rig:
    """A chain of ``count`` joints, the vertices weighted to joints spread along it."""
    rng = np.random.default_rng(count)
    skeleton = Skeleton(np.tile([0.0, 0.1, 0.0], (count, 1)), [-1, *range(count - 1)])
    vertices = rng.normal(size=(40, 3))
    weights = np.zeros((40, count))
    weights[np.arange(40), np.linspace(0, count - 1, 40).astype(int)] = 0.5
    weights[np.arange(40), count - 1 - np.linspace(0, count - 1, 40).astype(int)] += 0.5
    return Rig(skeleton, Mesh(vertices, random_faces(rng, 0, 40, 30)), weights, "chain")


# --- the validator's verdict ----------------------------------------------------------


@pytest.mark.parametrize("pose", ["rest", "euler"])
def test_the_6837_rigs_validate(model_base, pose, tmp_path, validate):
    # Their .attach rows sum to 1 only within 4e-4, and the validator holds weight sums to
    # 2e-7 per weight (ACCESSOR_WEIGHTS_NON_NORMALIZED, an error): by default the rows go
    # out normalised, as glTF requires.
    rig = load_rig(model_base)
    path = tmp_path / f"{model_base.name}.glb"
    write_glb(path, rig, POSES[pose](rig))
    back = read_back(path)
    np.testing.assert_allclose(
        back.weights(), np.asarray(rig.normalized().weights, dtype=np.float32), atol=1e-7
    )
    assert_valid(validate(path))


def test_weights_can_go_out_as_loaded_and_only_their_sums_are_flagged(
    models_dir, tmp_path, validate
):
    rig = load_rig(models_dir / "Model1")
    path = tmp_path / "Model1.glb"
    write_glb(path, rig, normalize_weights=False)
    report = validate(path)
    codes = issue_codes(report)
    assert set(codes) == {("ACCESSOR_WEIGHTS_NON_NORMALIZED", 0)}, codes
    weights = np.asarray(rig.weights)
    np.testing.assert_array_equal(read_back(path).weights(), weights.astype(np.float32))


@pytest.mark.parametrize("pose", ["rest", "euler", "trs"])
def test_the_sample_rig_validates(sample_base, pose, tmp_path, validate):
    rig = load_rig(sample_base)
    path = tmp_path / "sample.glb"
    write_glb(path, rig, POSES[pose](rig), normalize_weights=False)
    assert_valid(validate(path))


RIGS = {
    "general": general_rig,
    "sparse": lambda: general_rig(sparse=True),
    "carrier": carrier_rig,
    "300 joints": lambda: chain_rig(300),
}


@pytest.mark.parametrize("rig_name", RIGS)
def test_general_rigs_validate(rig_name, tmp_path, validate):
    rig = RIGS[rig_name]()
    for name, make in POSES.items():
        path = tmp_path / f"{name}.glb"
        write_glb(path, rig, make(rig), normalize_weights=False)
        assert_valid(validate(path))


# --- the file skins like the rig ------------------------------------------------------


@pytest.mark.parametrize("pose", ["rest", "euler", "trs"])
def test_skinning_the_file_gives_the_rigs_skin(model_base, pose, tmp_path):
    rig = load_rig(model_base)  # weights as loaded
    given = POSES[pose](rig)
    write_glb(tmp_path / "rig.glb", rig, given, normalize_weights=False)
    assert_skins_like(read_back(tmp_path / "rig.glb"), rig, given)


@pytest.mark.parametrize("pose", ["rest", "euler", "trs"])
@pytest.mark.parametrize("rig_name", RIGS)
def test_skinning_general_rigs_from_the_file(rig_name, pose, tmp_path):
    rig = RIGS[rig_name]()
    given = POSES[pose](rig)
    write_glb(tmp_path / "rig.glb", rig, given, normalize_weights=False)
    assert_skins_like(read_back(tmp_path / "rig.glb"), rig, given)


def test_the_sample_skins_from_the_file(sample_base, tmp_path):
    rig = load_rig(sample_base)
    pose = euler_pose(rig, 3)
    write_glb(tmp_path / "sample.glb", rig, pose, normalize_weights=False)
    assert_skins_like(read_back(tmp_path / "sample.glb"), rig, pose)


def assert_close_skins(got: np.ndarray, expected: np.ndarray) -> None:
    extent = float(np.ptp(expected, axis=0).max()) or 1.0
    np.testing.assert_allclose(got, expected, rtol=0, atol=2e-5 * extent)


@pytest.mark.parametrize("pose", ["rest", "trs"])
@pytest.mark.parametrize("rig_name", [*RIGS, "Model1"])
def test_our_reader_reads_the_file_back(rig_name, pose, models_dir, tmp_path):
    # The round trip through read_gltf: the file's rest pose is the pose exported.
    rig = load_rig(models_dir / "Model1") if rig_name == "Model1" else RIGS[rig_name]()
    given = POSES[pose](rig)
    write_glb(tmp_path / "rig.glb", rig, given, normalize_weights=False)
    back = read_gltf(tmp_path / "rig.glb")
    assert sorted(back.skeleton.names) == sorted(rig.skeleton.names)
    assert back.skeleton.is_joint.sum() == rig.skeleton.is_joint.sum()
    expected = rig.skin(rig.skeleton.rest_pose() if given is None else given)
    assert_close_skins(back.skin(back.skeleton.rest_pose()), expected)


# --- what the file holds --------------------------------------------------------------


def test_every_weight_survives(model_base, tmp_path):
    rig = load_rig(model_base)
    write_glb(tmp_path / "rig.glb", rig, normalize_weights=False)
    glb = read_back(tmp_path / "rig.glb")
    weights = np.asarray(rig.weights)
    influences = np.count_nonzero(weights, axis=1)
    (primitive,) = glb.primitives()
    assert glb.num_sets(primitive) == -(-influences.max() // 4)
    if model_base.name == "Model1":
        assert influences.max() == 13 and glb.num_sets(primitive) == 4
    assert glb.skin.joints == list(range(rig.num_joints))
    np.testing.assert_array_equal(glb.weights(), weights.astype(np.float32))
    for s in range(glb.num_sets(primitive)):
        joints_spec = glb.gltf.accessors[getattr(primitive.attributes, f"JOINTS_{s}")]
        weights_spec = glb.gltf.accessors[getattr(primitive.attributes, f"WEIGHTS_{s}")]
        assert (joints_spec.componentType, joints_spec.type) == (UNSIGNED_BYTE, "VEC4")
        assert (weights_spec.componentType, weights_spec.type) == (FLOAT, "VEC4")
    # Largest weight first; padding is joint 0 with weight 0.
    sets = range(glb.num_sets(primitive))
    attrs = primitive.attributes
    joints = np.hstack([glb.accessor(getattr(attrs, f"JOINTS_{s}")) for s in sets])
    stacked = np.hstack([glb.accessor(getattr(attrs, f"WEIGHTS_{s}")) for s in sets])
    assert np.all(np.diff(stacked, axis=1) <= 0)
    assert np.all(joints[stacked == 0] == 0)
    assert np.array_equal(np.count_nonzero(stacked, axis=1), influences)


def test_sparse_weights_are_written_like_dense(tmp_path):
    write_glb(tmp_path / "dense.glb", general_rig(), normalize_weights=False)
    write_glb(tmp_path / "sparse.glb", general_rig(sparse=True), normalize_weights=False)
    assert (tmp_path / "dense.glb").read_bytes() == (tmp_path / "sparse.glb").read_bytes()


@pytest.mark.parametrize("pose", ["rest", "euler", "trs"])
def test_the_nodes_hold_the_rest_or_pose_trs(pose, tmp_path):
    rig = general_rig()
    skeleton = rig.skeleton
    given = POSES[pose](rig)
    write_glb(tmp_path / "rig.glb", rig, given, normalize_weights=False)
    glb = read_back(tmp_path / "rig.glb")
    t, q, s = glb.node_trs()
    joints = np.arange(skeleton.num_joints)
    assert [glb.gltf.nodes[j].name for j in joints] == list(skeleton.names)
    assert glb.parents()[: skeleton.num_joints] == skeleton.parents.tolist()
    if given is None:
        expected = (skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
    elif isinstance(given, Pose):
        expected = (given.translations, given.rotations, given.scales)
    else:
        expected = (
            skeleton.offsets,
            skeleton.pose_from_euler(given).rotations,
            skeleton.rest_scales,
        )
    for got, want in zip((t, q, s), expected, strict=True):
        np.testing.assert_array_equal(got[joints], want)  # JSON keeps float64 exactly
    np.testing.assert_allclose(
        glb.inverse_bind_matrices(), rig.inverse_bind_matrices, rtol=1e-6, atol=1e-6
    )


def test_the_6837_nodes_hold_their_offsets(models_dir, tmp_path):
    rig = load_rig(models_dir / "Model1")
    write_glb(tmp_path / "rig.glb", rig, normalize_weights=False)
    glb = read_back(tmp_path / "rig.glb")
    t, q, s = glb.node_trs()
    count = rig.num_joints
    np.testing.assert_array_equal(t[:count], rig.skeleton.offsets)
    np.testing.assert_array_equal(q[:count], np.tile([0.0, 0.0, 0.0, 1.0], (count, 1)))
    np.testing.assert_array_equal(s[:count], np.ones((count, 3)))


def test_non_joint_nodes_are_plain_nodes(tmp_path):
    rig = carrier_rig()
    write_glb(tmp_path / "rig.glb", rig, normalize_weights=False)
    glb = read_back(tmp_path / "rig.glb")
    assert [n.name for n in glb.gltf.nodes[:3]] == ["carrier", "left", "right"]
    assert glb.skin.joints == [1, 2]
    assert glb.skin.skeleton == 0
    assert glb.gltf.nodes[0].children == [1, 2]
    np.testing.assert_allclose(
        glb.inverse_bind_matrices(), rig.inverse_bind_matrices[1:], rtol=0, atol=1e-6
    )
    # Weight column j (of the rig) is skin joint j - 1: column 0 belongs to no joint.
    np.testing.assert_array_equal(glb.weights(), np.asarray(rig.weights)[:, 1:])


def test_weight_on_a_non_joint_node_makes_it_a_skin_joint(tmp_path):
    rig = carrier_rig()
    weights = np.asarray(rig.weights).copy()
    weights[2] = [0.5, 0.25, 0.25]  # as a glTF rigid part's node has
    weighted = Rig(rig.skeleton, rig.mesh, weights)
    pose = np.array([[0.3, 0.0, 0.2], [0.0, 0.5, 0.0], [0.2, 0.0, -0.4]])
    write_glb(tmp_path / "rig.glb", weighted, pose, normalize_weights=False)
    glb = read_back(tmp_path / "rig.glb")
    assert glb.gltf.skins[0].joints == [0, 1, 2]
    assert_skins_like(glb, weighted, pose)


@pytest.mark.parametrize(("count", "kind"), [(256, UNSIGNED_BYTE), (257, UNSIGNED_SHORT)])
def test_joint_indices_widen_past_256_joints(count, kind, tmp_path):
    rig = chain_rig(count)
    write_glb(tmp_path / "rig.glb", rig, normalize_weights=False)
    glb = read_back(tmp_path / "rig.glb")
    (primitive,) = glb.primitives()
    assert glb.gltf.accessors[primitive.attributes.JOINTS_0].componentType == kind
    np.testing.assert_array_equal(glb.weights(), np.asarray(rig.weights))


def test_mesh_parts_become_primitives_with_their_own_indices(tmp_path):
    rig = general_rig()
    write_glb(tmp_path / "rig.glb", rig, normalize_weights=False)
    glb = read_back(tmp_path / "rig.glb")
    primitives = glb.primitives()
    assert len(primitives) == len(rig.mesh.parts) == 2
    for primitive, part in zip(primitives, rig.mesh.parts, strict=True):
        assert primitive.mode == 4
        assert primitive.extras == {"name": part.name}
        indices = glb.accessor(primitive.indices)
        assert glb.gltf.accessors[primitive.indices].componentType == UNSIGNED_INT
        faces = rig.mesh.faces[part.face_start : part.face_stop]
        np.testing.assert_array_equal(indices.reshape(-1, 3), faces - part.vertex_start)
        np.testing.assert_array_equal(
            glb.accessor(primitive.attributes.POSITION),
            rig.rest_points[part.vertex_start : part.vertex_stop],
        )
    assert glb.num_sets(primitives[0]) == 2  # up to 7 influences


def test_a_part_whose_faces_leave_its_vertices_is_refused(tmp_path):
    mesh = Mesh(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]],
        [[0, 1, 2], [1, 3, 2]],
        [MeshPart("a", 0, 3, 0, 2), MeshPart("b", 3, 4, 2, 2)],
    )
    rig = Rig(Skeleton([[0, 0, 0], [0, 1, 0]], [-1, 0]), mesh, np.tile([0.0, 1.0], (4, 1)))
    with pytest.raises(ValueError, match="mesh part 'a'"):
        write_glb(tmp_path / "rig.glb", rig, normalize_weights=False)


def test_normals_are_the_rest_normals_and_unit_everywhere(tmp_path, validate):
    vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [3, 3, 3], [2, 0, 0], [4, 0, 0]]
    # Vertex 3 is on no face; 4 and 5 only on a degenerate one: no normal of their own.
    faces = [[0, 1, 2], [1, 4, 5]]
    rig = Rig(Skeleton([[0, 0, 0], [0, 1, 0]], [-1, 0]), Mesh(vertices, faces), np.ones((6, 2)) / 2)
    write_glb(tmp_path / "rig.glb", rig, normalize_weights=False)
    glb = read_back(tmp_path / "rig.glb")
    (primitive,) = glb.primitives()
    normals = glb.accessor(primitive.attributes.NORMAL)
    computed = rig.vertex_normals.compute(rig.rest_points)
    assert not computed[3:].any()
    np.testing.assert_array_equal(normals[:3], computed[:3])
    np.testing.assert_array_equal(normals[3:], np.tile([0.0, 0.0, 1.0], (3, 1)))
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=0, atol=1e-6)
    assert_valid(validate(tmp_path / "rig.glb"))


def test_the_glb_container_and_its_layout(models_dir, tmp_path):
    rig = load_rig(models_dir / "Model1")
    write_glb(tmp_path / "rig.glb", rig, euler_pose(rig), normalize_weights=False)
    data = (tmp_path / "rig.glb").read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    json_length, json_type = struct.unpack_from("<I4s", data, 12)
    assert json_type == b"JSON" and json_length % 4 == 0
    document = json.loads(data[20 : 20 + json_length])
    bin_length, bin_type = struct.unpack_from("<I4s", data, 20 + json_length)
    assert bin_type == b"BIN\x00" and bin_length % 4 == 0
    assert 28 + json_length + bin_length == len(data)
    (buffer,) = document["buffers"]
    assert "uri" not in buffer and bin_length - 3 <= buffer["byteLength"] <= bin_length

    glb = read_back(tmp_path / "rig.glb")
    gltf = glb.gltf
    mesh_index = len(gltf.nodes) - 1
    assert gltf.scene == 0
    assert gltf.scenes[0].nodes == [rig.skeleton.root, mesh_index]
    mesh_node = glb.mesh_node
    assert gltf.nodes.index(mesh_node) == mesh_index
    assert (mesh_node.mesh, mesh_node.skin) == (0, 0)
    assert mesh_index not in [c for n in gltf.nodes for c in n.children or []]
    assert mesh_node.translation is mesh_node.rotation is mesh_node.scale is None
    assert mesh_node.matrix is None
    assert glb.skin.skeleton == rig.skeleton.root

    (primitive,) = glb.primitives()
    attributes = json.loads(primitive.attributes.to_json())
    vertex_views = {gltf.accessors[a].bufferView for a in attributes.values() if a is not None}
    index_view = gltf.accessors[primitive.indices].bufferView
    ibm_view = gltf.accessors[glb.skin.inverseBindMatrices].bufferView
    for number, view in enumerate(gltf.bufferViews):
        assert view.byteOffset % 4 == 0 and view.byteStride is None
        expected = (
            ARRAY_BUFFER
            if number in vertex_views
            else ELEMENT_ARRAY_BUFFER
            if number == index_view
            else None
        )
        assert view.target == expected, number
    assert gltf.bufferViews[ibm_view].target is None
    ibm = gltf.accessors[glb.skin.inverseBindMatrices]
    assert (ibm.componentType, ibm.type, ibm.count) == (FLOAT, "MAT4", rig.num_joints)
    assert primitive.mode == 4
    assert gltf.accessors[primitive.indices].componentType == UNSIGNED_INT

    position = gltf.accessors[primitive.attributes.POSITION]
    points = glb.accessor(primitive.attributes.POSITION)
    np.testing.assert_array_equal(points, rig.rest_points)
    assert position.min == points.min(axis=0).tolist()
    assert position.max == points.max(axis=0).tolist()
    normals = glb.accessor(primitive.attributes.NORMAL)
    assert gltf.accessors[primitive.attributes.NORMAL].type == "VEC3"
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=0, atol=1e-6)


# --- failures -------------------------------------------------------------------------


def test_a_failed_write_leaves_the_old_file_and_no_temporary_file(tmp_path, monkeypatch):
    path = tmp_path / "rig.glb"
    path.write_bytes(b"the old file")
    real_fsync = os.fsync
    seen = []

    def fail_midway(fd):
        # The new bytes are in the temporary file beside the target; then the disk fails.
        (temporary,) = [p for p in tmp_path.iterdir() if p != path]
        seen.append(temporary.stat().st_size)
        real_fsync(fd)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "fsync", fail_midway)
    with pytest.raises(OSError, match="No space left"):
        write_glb(path, general_rig(), normalize_weights=False)
    assert seen and seen[0] > 1000
    assert path.read_bytes() == b"the old file"
    assert list(tmp_path.iterdir()) == [path]


def test_a_failed_rename_leaves_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "rig.glb"
    path.write_bytes(b"the old file")

    def refuse(source, target):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(files.os, "replace", refuse)
    with pytest.raises(PermissionError):
        write_glb(path, general_rig(), normalize_weights=False)
    assert path.read_bytes() == b"the old file"
    assert list(tmp_path.iterdir()) == [path]


def test_a_bad_pose_writes_nothing(tmp_path):
    path = tmp_path / "rig.glb"
    path.write_bytes(b"the old file")
    rig = general_rig()
    with pytest.raises(ValueError, match="shape"):
        write_glb(path, rig, np.zeros((rig.num_joints + 1, 3)), normalize_weights=False)
    with pytest.raises(ValueError, match="joint"):
        write_glb(path, rig, Pose(np.tile([0.0, 0.0, 0.0, 1.0], (2, 1))), normalize_weights=False)
    assert path.read_bytes() == b"the old file"
    assert list(tmp_path.iterdir()) == [path]


def test_atomic_write_bytes_replaces_the_file(tmp_path):
    path = tmp_path / "out.bin"
    path.write_bytes(b"old")
    files.atomic_write_bytes(path, b"\x00new\xff")
    assert path.read_bytes() == b"\x00new\xff"
    assert list(tmp_path.iterdir()) == [path]


# --- a clip as the file's animation ----------------------------------------------------


def keyed_clip(skeleton: Skeleton, seed: int = 0, translations: bool = False):
    """Four keys of random poses around the rest pose, at uneven times from 0.2 s."""
    from skeleton_core import KeyedClip

    rng = np.random.default_rng(seed)
    poses = [
        skeleton.pose_from_euler(rng.uniform(-0.7, 0.7, (skeleton.num_joints, 3))) for _ in range(4)
    ]
    moved = None
    if translations:
        moved = np.stack(
            [skeleton.offsets + rng.normal(0, 0.05, skeleton.offsets.shape) for _ in poses]
        )
    return KeyedClip("wave", [0.2, 0.45, 1.0, 1.6], np.stack([p.rotations for p in poses]), moved)


def assert_same_trs(clip, back, source_nodes, times) -> None:
    """``back`` (read from the file, joints in file order) samples as ``clip``."""
    order = np.asarray(source_nodes)  # back's joint j is node (= clip joint) order[j]
    want, got = clip.sample_many(times), back.sample_many(times)
    np.testing.assert_allclose(got.translations, want.translations[:, order], atol=2e-6)
    np.testing.assert_allclose(got.scales, want.scales[:, order], atol=2e-6)
    dots = np.abs(np.sum(got.rotations * want.rotations[:, order], axis=-1))
    np.testing.assert_allclose(dots, 1.0, atol=2e-6)


def test_a_keyed_clip_plays_back_the_same_from_the_file(models_dir, tmp_path, validate):
    from skeleton_core import load_animations

    rig = load_rig(models_dir / "Model1")
    keys = keyed_clip(rig.skeleton, translations=True)
    clip = keys.to_clip(rig.skeleton)
    path = tmp_path / "wave.glb"
    write_glb(path, rig, clip=clip)
    assert_valid(validate(path), warnings_allowed=True)

    back_rig = load_rig(path)
    (back,) = load_animations(path, back_rig)
    assert back.name == "wave"
    assert (back.start, back.end) == pytest.approx((0.2, 1.6))
    times = np.linspace(0.0, 1.8, 61)  # before, between, on and after the keys
    assert_same_trs(clip, back, back_rig.source_nodes, times)
    expected = rig.normalized()  # the file's weight rows sum to 1
    for t in times[::6]:
        assert_close_skins(back_rig.skin(back.sample(t)), expected.skin(clip.sample(t)))


def test_the_animation_json_is_as_the_spec_asks(models_dir, tmp_path):
    rig = load_rig(models_dir / "Model1")
    clip = keyed_clip(rig.skeleton).to_clip(rig.skeleton)
    path = tmp_path / "wave.glb"
    write_glb(path, rig, clip=clip)
    glb = GlbFile(path)
    (animation,) = glb.gltf.animations
    assert animation.name == "wave"
    assert len(animation.samplers) == len(animation.channels) == len(clip.tracks)
    for channel, track in zip(animation.channels, clip.tracks, strict=True):
        sampler = animation.samplers[channel.sampler]
        assert (channel.target.node, channel.target.path) == (track.joint, track.path)
        assert sampler.interpolation == track.interpolation
        times = glb.gltf.accessors[sampler.input]
        assert (times.type, times.componentType) == ("SCALAR", FLOAT)
        assert times.min == [float(np.float32(track.times[0]))]
        assert times.max == [float(np.float32(track.times[-1]))]
        values = glb.gltf.accessors[sampler.output]
        assert (values.type, values.componentType) == ("VEC4", FLOAT)
        np.testing.assert_allclose(glb.accessor(sampler.output), track.values, atol=1e-7)


def test_cubic_and_step_tracks_round_trip(sample_base, tmp_path, validate):
    from skeleton_core import Clip, Track, load_animations

    rig = load_rig(sample_base)
    skeleton = rig.skeleton
    rng = np.random.default_rng(3)
    times = np.array([0.0, 0.3, 0.9])
    rotations = rng.normal(size=(3, 4))
    rotations /= np.linalg.norm(rotations, axis=1, keepdims=True)
    cubic_rotation = np.stack(
        [rng.normal(0, 0.3, (3, 4)), rotations, rng.normal(0, 0.3, (3, 4))], axis=1
    )
    cubic_translation = skeleton.offsets[1] + rng.normal(0, 0.05, (3, 3, 3))
    tracks = [
        Track(1, "rotation", "CUBICSPLINE", times, cubic_rotation),
        Track(1, "translation", "CUBICSPLINE", times, cubic_translation),
        Track(2, "scale", "STEP", times[:2], np.array([[1.0, 1.2, 0.9], [0.8, 1.0, 1.1]])),
        Track(2, "rotation", "STEP", times, rotations),
        Track(3, "translation", "LINEAR", times[1:], skeleton.offsets[3] + np.ones((2, 3))),
    ]
    rest = (skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
    clip = Clip("mixed", rest, tracks)
    path = tmp_path / "mixed.glb"
    write_glb(path, rig, clip=clip, normalize_weights=False)
    assert_valid(validate(path), warnings_allowed=True)
    glb = GlbFile(path)
    cubic = glb.gltf.animations[0].samplers[0]
    # CUBICSPLINE outputs: in-tangent, value, out-tangent for each key, in key order.
    np.testing.assert_allclose(glb.accessor(cubic.output), cubic_rotation.reshape(-1, 4), atol=1e-7)
    back_rig = load_rig(path)
    (back,) = load_animations(path, back_rig)
    assert [t.interpolation for t in back.tracks] == [t.interpolation for t in tracks]
    # Not on a key time: the file's float32 times sit up to 3e-8 s off, and STEP jumps there.
    assert_same_trs(clip, back, back_rig.source_nodes, np.linspace(-0.1, 1.0, 45) + 1e-4)


def test_a_gltf_files_own_animation_re_exports(gltf_dir, tmp_path, validate):
    from skeleton_core import load_animations

    source = gltf_dir / "RiggedFigure.gltf"
    rig = load_rig(source)
    (clip,) = load_animations(source, rig)
    path = tmp_path / "figure.glb"
    write_glb(path, rig, clip=clip)
    assert_valid(validate(path), warnings_allowed=True)
    back_rig = load_rig(path)
    (back,) = load_animations(path, back_rig)
    expected = rig.normalized()
    for t in np.linspace(clip.start, clip.end, 7):
        assert_close_skins(back_rig.skin(back.sample(t)), expected.skin(clip.sample(t)))


def test_a_clip_glTF_cannot_hold_is_refused(models_dir, tmp_path):
    from skeleton_core import Clip, Track

    rig = load_rig(models_dir / "Model1")
    skeleton = rig.skeleton
    rest = (skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
    turn = np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.6, 0.8]])
    twice = Clip("twice", rest, [Track(1, "rotation", "LINEAR", np.array([0.0, 1.0]), turn)] * 2)
    close = Clip("close", rest, [Track(1, "rotation", "LINEAR", np.array([1.0, 1 + 1e-9]), turn)])
    other = Clip("other", tuple(r[:5] for r in rest), [])
    path = tmp_path / "bad.glb"
    for clip, message in ((twice, "two tracks"), (close, "float32"), (other, "5 joints")):
        with pytest.raises(ValueError, match=message):
            write_glb(path, rig, clip=clip)
    assert not list(tmp_path.iterdir())


def test_a_clip_of_no_tracks_writes_no_animation(models_dir, tmp_path, validate):
    from skeleton_core import KeyedClip

    rig = load_rig(models_dir / "Model1")
    path = tmp_path / "still.glb"
    write_glb(path, rig, clip=KeyedClip.empty("still", rig.num_joints).to_clip(rig.skeleton))
    assert not GlbFile(path).gltf.animations


# --- whole scenes ---------------------------------------------------------------------


@pytest.mark.parametrize("source", ["fixture", "RobotExpressive.glb"])
def test_a_whole_scene_exports_with_its_rigid_parts(tmp_path, gltf_dir, validate, source):
    from exporter_fixtures import rigid_parts

    path = rigid_parts(tmp_path / "robot.glb") if source == "fixture" else gltf_dir / source
    rig = load_rig(path)
    rigid = np.flatnonzero(rig.weighted_joints & ~rig.skeleton.is_joint)
    assert len(rigid) >= 4, "the rig has rigid parts, weighted to non-joint nodes"
    angles = np.zeros((rig.num_joints, 3))
    angles[rigid] = [0.3, -0.2, 0.5]  # the rigid parts' own nodes turned
    angles[rig.skeleton.is_joint] = [0.1, 0.2, -0.1]
    out = tmp_path / "whole.glb"
    write_glb(out, rig)
    assert_valid(validate(out), warnings_allowed=source != "fixture")
    back = load_rig(out)
    back_angles = np.zeros((back.num_joints, 3))
    for joint, name in enumerate(rig.skeleton.names):
        back_angles[back.skeleton.joint_index(name)] = angles[joint]
    assert_close_skins(back.skin(back_angles), rig.skin(angles))


# --- characters read from FBX and USD -------------------------------------------------


def fbx_character(name: str):
    from fbx_reference import DATA

    rig = load_rig(DATA / f"{name}.fbx")
    clips = load_animations(DATA / f"{name}.fbx", rig)
    return rig, clips[0] if clips else None


def usd_character(tmp_path: Path):
    import usd_reference as usd

    path = tmp_path / "chain.usda"
    usd.author(path, usd.chain_spec(3, root_scale=0.01, animation=usd.animation(3)))
    rig = load_rig(path)
    (clip,) = load_animations(path, rig)
    return rig, clip


CHARACTERS = {
    "chain.fbx": lambda tmp_path: fbx_character("chain"),
    "mixamo.fbx": lambda tmp_path: fbx_character("mixamo"),
    "prop.fbx": lambda tmp_path: fbx_character("prop"),
    "chain.usda": usd_character,
}


@pytest.mark.parametrize("name", CHARACTERS)
def test_fbx_and_usd_characters_validate_and_skin_like_the_rig(name, tmp_path, validate):
    # What a user exports after opening an FBX or USD file: a pose, or a clip played.
    rig, clip = CHARACTERS[name](tmp_path)
    pose = trs_pose(rig, 4)
    write_glb(tmp_path / "posed.glb", rig, pose)
    assert_valid(validate(tmp_path / "posed.glb"))
    if len(rig.mesh.parts) <= 1:  # one mesh node: skin it here by the spec's formula
        assert_skins_like(read_back(tmp_path / "posed.glb"), rig.normalized(), pose)
    back = read_gltf(tmp_path / "posed.glb")
    assert_close_skins(back.skin(back.skeleton.rest_pose()), rig.normalized().skin(pose))
    if clip is None:
        return
    # The window exports the pose shown at the playhead with the clip.
    path = tmp_path / "clip.glb"
    write_glb(path, rig, clip.sample((clip.start + clip.end) / 2), clip=clip)
    assert_valid(validate(path))
    back = read_gltf(path)
    (back_clip,) = load_animations(path, back)
    for time in np.linspace(clip.start, clip.end, 5):
        assert_close_skins(
            back.skin(back_clip.sample(time)), rig.normalized().skin(clip.sample(time))
        )
