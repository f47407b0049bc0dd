"""Loading glTF stays linear: each top-level array is checked once, however often it is
looked up; several influence sets are read side by side as the specification says."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import gltf_reference as gref
import numpy as np
import pytest
import reference as ref

from skeleton_core import RigFormatError, load_animations, load_rig
from skeleton_core.io import gltf_primitives
from skeleton_core.io.gltf_container import GltfDocument
from skeleton_core.io.gltf_format import gltf_skins

FLOAT, UBYTE, USHORT = 5126, 5121, 5123


def many_parts(tmp_path: Path, meshes: int, sets: int = 1, seed: int = 0) -> Path:
    """A 3-joint chain and ``meshes`` mesh nodes of that skin, each its own mesh of one
    primitive of 6 random vertices with its own accessors (POSITION, ``sets`` JOINTS /
    WEIGHTS pairs, indices): 2 + 2 ``sets`` accessors a mesh."""
    rng = np.random.default_rng(seed)
    builder = gref.Builder()
    doc = gref.chain_document(builder)
    doc["nodes"][0]["mesh"] = 0
    doc["meshes"] = []
    for m in range(meshes):
        attributes = {
            "POSITION": builder.accessor(rng.uniform(-1, 1, (6, 3)), FLOAT, "VEC3"),
        }
        for s in range(sets):
            weights = rng.uniform(0.0, 1.0, (6, 4)) * (rng.random((6, 4)) < 0.7)
            attributes[f"JOINTS_{s}"] = builder.accessor(rng.integers(0, 3, (6, 4)), UBYTE, "VEC4")
            attributes[f"WEIGHTS_{s}"] = builder.accessor(weights, FLOAT, "VEC4")
        indices = builder.accessor(np.arange(6), USHORT, "SCALAR")
        doc["meshes"].append({"primitives": [{"attributes": attributes, "indices": indices}]})
        if m:
            doc["nodes"].append({"name": f"part {m}", "mesh": m, "skin": 0})
            doc["scenes"][0]["nodes"].append(len(doc["nodes"]) - 1)
    return builder.write(tmp_path / f"parts-{meshes}.glb", glb=True)


class Checks:
    """Counts the checks of each top-level array and the lookups of each."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.checked: Counter[str] = Counter()
        self.looked_up: Counter[str] = Counter()
        check, look_up = GltfDocument._checked_array, GltfDocument.items

        def counted_check(doc: GltfDocument, array: str) -> list:
            self.checked[array] += 1
            return check(doc, array)

        def counted_lookup(doc: GltfDocument, array: str) -> list:
            self.looked_up[array] += 1
            return look_up(doc, array)

        monkeypatch.setattr(GltfDocument, "_checked_array", counted_check)
        monkeypatch.setattr(GltfDocument, "items", counted_lookup)


@pytest.mark.parametrize("meshes", [5, 200])
def test_each_top_level_array_is_checked_once_whatever_the_lookups(tmp_path, monkeypatch, meshes):
    path = many_parts(tmp_path, meshes)
    checks = Checks(monkeypatch)
    rig = load_rig(path)
    assert rig.num_vertices == 6 * meshes
    # Every primitive looks its accessors up, several times each ...
    assert checks.looked_up["accessors"] >= 4 * meshes
    # ... and each array is checked once, for 5 meshes as for 200.
    assert set(checks.checked) >= {"accessors", "bufferViews", "buffers", "nodes", "meshes"}
    assert max(checks.checked.values()) == 1, checks.checked
    document, buffers = gref.load(path)
    np.testing.assert_allclose(
        rig.skin(rig.skeleton.rest_pose()),
        gref.skinned_positions(document, buffers, 0),
        atol=2e-5,
    )


def test_the_other_readers_check_each_array_once_per_document(tmp_path, monkeypatch):
    path = many_parts(tmp_path, 50)
    checks = Checks(monkeypatch)
    scene, skin = gltf_skins(path)  # the whole scene first, then the one skin
    assert scene.index is None and scene.num_vertices == skin.num_vertices == 300
    assert max(checks.checked.values()) == 1, checks.checked
    rig = load_rig(path)
    checks.checked.clear()
    assert load_animations(path, rig) == []
    assert max(checks.checked.values(), default=1) == 1, checks.checked


@pytest.mark.parametrize("array", ["accessors", "bufferViews", "meshes", "nodes"])
def test_an_entry_that_is_not_an_object_is_refused_on_every_lookup(tmp_path, array):
    path = many_parts(tmp_path, 3)
    data = path.read_bytes()
    length = int.from_bytes(data[12:16], "little")
    document = json.loads(data[20 : 20 + length])
    document[array].append(7)  # the last entry: no reader needs it to find the others
    builder = gref.Builder()
    builder.doc, builder.blob = document, bytearray(data[20 + length + 8 :])
    bad = builder.write(tmp_path / "bad.glb", glb=True)
    with pytest.raises(
        RigFormatError, match=rf"{array}\[{len(document[array]) - 1}\]: expected an object"
    ):
        load_rig(bad)
    doc = GltfDocument(bad)
    for _ in range(2):  # a failed check is not remembered as a pass
        with pytest.raises(RigFormatError, match="expected an object"):
            doc.items(array)


@pytest.mark.parametrize("sets", [2, 3, 4])
def test_several_influence_sets_skin_as_the_spec_says(tmp_path, sets):
    path = many_parts(tmp_path, 12, sets=sets, seed=sets)
    rig = load_rig(path)
    assert rig.skin_weights.layout == "csr"  # more than 4 non-zero weights on some rows
    document, buffers = gref.load(path)
    at_rest = gref.skinned_positions(document, buffers, 0)
    np.testing.assert_allclose(rig.skin(rig.skeleton.rest_pose()), at_rest, atol=2e-5)
    angles = np.random.default_rng(3).uniform(-1.0, 1.0, size=(rig.num_joints, 3))
    rotations = {}
    for k, node in enumerate(rig.source_nodes):
        rest = gref.quaternion_matrix(document["nodes"][node].get("rotation", [0, 0, 0, 1]))
        rotations[node] = rest @ ref.euler_xyz(*angles[k])
    expected = gref.skinned_positions(document, buffers, 0, rotations)
    np.testing.assert_allclose(rig.skin(angles), expected, atol=2e-5)


def test_sets_side_by_side_are_hstacked_whatever_their_types_and_strides():
    rng = np.random.default_rng(4)
    bytes_ = rng.integers(0, 255, size=(10, 20)).astype(np.uint8)
    strided = np.ndarray((10, 4), np.uint8, buffer=bytes_, offset=1, strides=(20, 1))
    sets = [rng.integers(0, 255, (10, 4)).astype(np.uint8), strided]
    np.testing.assert_array_equal(gltf_primitives._side_by_side(sets), np.hstack(sets))
    mixed = [sets[0], rng.integers(0, 9999, (10, 4)).astype(np.uint16)]
    ours = gltf_primitives._side_by_side(mixed)
    assert ours.dtype == np.uint16
    np.testing.assert_array_equal(ours, np.hstack(mixed))
    floats = [rng.random((10, 4)).astype(np.float32) for _ in range(3)]
    np.testing.assert_array_equal(gltf_primitives._side_by_side(floats), np.hstack(floats))


def set_values(path: Path, key: str, row: int, column: int, value) -> Path:
    """The file with one component of the first mesh's ``key`` accessor replaced."""
    document, (blob,) = gref.load(path)
    accessor = document["accessors"][document["meshes"][0]["primitives"][0]["attributes"][key]]
    view = document["bufferViews"][accessor["bufferView"]]
    dtype = np.float32 if key.startswith("WEIGHTS") else np.uint8
    data = bytearray(blob)
    values = np.frombuffer(data, dtype, count=24, offset=view["byteOffset"]).copy()
    values[4 * row + column] = value
    data[view["byteOffset"] : view["byteOffset"] + values.nbytes] = values.tobytes()
    builder = gref.Builder()
    builder.doc, builder.blob = document, data
    return builder.write(path, glb=True)


def test_the_first_bad_joint_of_the_sets_side_by_side_is_named(tmp_path):
    path = many_parts(tmp_path, 1, sets=3)
    set_values(path, "WEIGHTS_2", 1, 3, 0.5)
    set_values(path, "JOINTS_2", 1, 3, 200)  # row 1, column 11 of the sets side by side
    set_values(path, "WEIGHTS_0", 4, 0, 0.5)
    set_values(path, "JOINTS_0", 4, 0, 100)  # row 4, column 0: later
    with pytest.raises(RigFormatError, match="joint index 200 is beyond the skin's 3 joints"):
        load_rig(path)
    set_values(path, "WEIGHTS_1", 5, 2, -1.0)  # a bad weight is named before any joint
    with pytest.raises(RigFormatError, match="weights must be finite and non-negative"):
        load_rig(path)


def deep_chain(tmp_path: Path, depth: int, cycle: bool = False) -> Path:
    """The mesh and its 3-joint chain under ``depth`` nested plain nodes (optionally with
    the last one's child the first: a cycle off the scene)."""
    builder = gref.Builder()
    doc = gref.chain_document(builder)
    doc["meshes"] = many_parts_mesh(builder)
    first = len(doc["nodes"])
    for k in range(depth):
        doc["nodes"].append({"name": f"level {k}", "children": [first + k + 1]})
    doc["nodes"][-1]["children"] = [first] if cycle else [1]  # 1: the chain's root
    doc["scenes"][0]["nodes"] = [0] + ([] if cycle else [first])
    if cycle:
        doc["scenes"][0]["nodes"].append(1)
    return builder.write(tmp_path / "deep.glb", glb=True)


def many_parts_mesh(builder: gref.Builder) -> list:
    rng = np.random.default_rng(1)
    attributes = {
        "POSITION": builder.accessor(rng.uniform(-1, 1, (3, 3)), FLOAT, "VEC3"),
        "JOINTS_0": builder.accessor(np.tile([0, 1, 2, 0], (3, 1)), UBYTE, "VEC4"),
        "WEIGHTS_0": builder.accessor(np.tile([0.5, 0.25, 0.25, 0], (3, 1)), FLOAT, "VEC4"),
    }
    return [{"primitives": [{"attributes": attributes}]}]


def test_a_deep_node_chain_reads_and_a_cycle_in_one_is_named(tmp_path):
    # 500 deep: the plain reference walks the tree recursively.
    rig = load_rig(deep_chain(tmp_path, 500))
    assert rig.num_joints == 3 + 500  # the joints, then every ancestor up to the root
    document, buffers = gref.load(deep_chain(tmp_path, 500))
    np.testing.assert_allclose(
        rig.skin(rig.skeleton.rest_pose()), gref.skinned_positions(document, buffers, 0), atol=1e-5
    )
    with pytest.raises(RigFormatError, match=r"nodes\[4\]: the node hierarchy has a cycle"):
        load_rig(deep_chain(tmp_path, 50, cycle=True))
