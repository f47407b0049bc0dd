"""Write the Blender test fixtures of tests/data/fbx/ and tests/data/usd/ (bpy, not a
project dependency).

Run with a Python that has ``bpy`` (``pip install bpy==5.0.1`` into its own venv):

    RIGSCOPE_DATA=../shared/data/models \
        /var/tmp/bpyvenv/bin/python scripts/make_blender_fixtures.py tests/data/fbx

Each FBX fixture ``NAME.fbx`` gets ``NAME.npz`` beside it, all from Blender:
``C`` (4, 4), Blender world -> FBX file coordinates (the exporter's axis conversion;
units are kept: ``FBX_SCALE_UNITS``); for each mesh object ``rest/<object>`` and
``posed/<object>`` (n, 3), its evaluated (deformed) vertices in Blender world space; for
each bone ``bone_rest/<bone>`` and ``bone_posed/<bone>`` (4, 4), its world matrix.

A fixture with an action is exported with it baked as one anim stack (Blender writes a
linear key per frame of its Bezier curves): ``fps``, ``frames`` (F,) the sampled frames
(the first is the stack's start; some lie between the action's own keys, on Bezier
segments), and ``anim/<k>/<object>`` (n, 3), the evaluated world vertices at
``frames[k]``.

The characters (chain, model1_small, mixamo, prop) are also written as USD by
``wm.usd_export`` (armatures, skinning and animation: a time sample per frame) into the
``usd`` folder beside the FBX one, ``NAME.usda`` or ``NAME.usdc``, with ``NAME.npz``:
``C`` (4, 4), Blender world -> the stage's world (its axis conversion and unit scale),
``fps``, ``frames``, ``rest/<object>`` and ``anim/<k>/<object>`` as above (frame ``f``
is the stage's time code ``f``).

- ``chain``: a ribbon skinned to a chain of three bones; an action of moves, turns and
  a growing leaf.
- ``model1_small``: Model1 of the 6.837 rigs (read from ``RIGSCOPE_DATA``), its mesh
  decimated by Blender to about 670 vertices, each kept vertex weighted as its nearest
  original one (normalised); bone j runs from joint j towards its child and takes the
  .attach's column of joint j (the root bone none); the data turned z-up for Blender
  and back to y-up in both files; an action over six joints. A derivative: the shared
  files themselves stay outside the repository.
- ``mixamo``: Mixamo's layout, an armature scaled 0.01 and turned 90 degrees about x,
  bones named ``mixamorig:...`` (USD writes ``mixamorig_...``); its USD is y-up in
  centimetres.
- ``prop``: the chain holding a rigid cube parented to its last bone and a rigid base
  parented to the armature object, with the chain's action but the last bone turning
  (not growing); the ribbon's top row has no weights.

``model_sized.fbx`` (no .npz: the benchmark's, scripts/bench/formats_bench.py) is a rig of
Model1's size, 13,336 vertices and 18 bones: a tube of 1,667 rings of 8 points around a
chain of 18 bones, each point weighted to its two nearest bones. Not Model1 itself (that
data stays outside the repository).
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import bpy
import numpy as np
from bpy_extras.io_utils import axis_conversion
from mathutils import Euler, Matrix
from mathutils.kdtree import KDTree

AXIS_FORWARD, AXIS_UP = "-Z", "Y"


def reset() -> None:
    bpy.ops.wm.read_factory_settings(use_empty=True)


def armature(name: str, bones: list[tuple[str, tuple, tuple, str | None]], connect: bool = True):
    """An armature object with bones (name, head, tail, parent) in armature space, each
    joined to its parent's tail if ``connect``."""
    data = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    for bone_name, head, tail, parent in bones:
        bone = data.edit_bones.new(bone_name)
        bone.head, bone.tail = head, tail
        if parent is not None:
            bone.parent = data.edit_bones[parent]
            bone.use_connect = connect
    bpy.ops.object.mode_set(mode="OBJECT")
    return obj


def ribbon(name: str, axis_range: tuple[float, float], width: float, rows: int, up: int):
    """A strip of quads along coordinate ``up`` (1: y, 2: z), ``width`` wide in x."""
    lo, hi = axis_range
    verts, faces = [], []
    for r in range(rows + 1):
        h = lo + (hi - lo) * r / rows
        for x in (-width / 2, width / 2):
            point = [x, 0.0, 0.0]
            point[up] = h
            point[3 - up] = 0.05 * width * math.sin(3 * r)  # not flat: a 3D test
            verts.append(point)
        if r:
            a = 2 * (r - 1)
            faces.append((a, a + 1, a + 3, a + 2))
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def skin(obj, arm, bone_spans: list[tuple[str, float, float]], up: int, bare: float = math.inf):
    """Hat-function weights of each bone over its span along coordinate ``up``; points
    above ``bare`` get none (the armature modifier leaves them with the object)."""
    obj.parent = arm
    modifier = obj.modifiers.new("Armature", "ARMATURE")
    modifier.object = arm
    heights = np.array([v.co[up] for v in obj.data.vertices])
    raw = []
    for _name, lo, hi in bone_spans:
        centre, half = (lo + hi) / 2, (hi - lo)
        raw.append(np.maximum(0.0, 1.0 - np.abs(heights - centre) / half))
    raw = np.array(raw)
    raw /= raw.sum(axis=0)
    for (name, _lo, _hi), column in zip(bone_spans, raw, strict=True):
        group = obj.vertex_groups.new(name=name)
        for v, w in enumerate(column):
            if w > 0 and heights[v] <= bare:
                group.add([v], float(w), "REPLACE")


def cube(name: str, size: float):
    mesh = bpy.data.meshes.new(name)
    s = size / 2
    verts = [(x, y, z) for x in (-s, s) for y in (-s, s) for z in (-s, s)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    mesh.from_pydata(verts, [], faces)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def snapshot(arm) -> tuple[dict, dict]:
    """Every mesh object's evaluated world vertices, every bone's world matrix."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    points = {}
    for obj in bpy.context.scene.objects:
        if obj.type != "MESH":
            continue
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        world = np.array(evaluated.matrix_world)
        local = np.array([v.co[:] for v in mesh.vertices])
        points[obj.name] = local @ world[:3, :3].T + world[:3, 3]
        evaluated.to_mesh_clear()
    bones = {
        b.name: np.array(arm.matrix_world @ b.matrix)
        for b in arm.evaluated_get(depsgraph).pose.bones
    }
    return points, bones


# An action: bone -> path -> [(frame, value)], Bezier keys (Blender's default). Its
# first frame is the rest pose, so the file's default transforms are the rest's.
Action = dict[str, dict[str, list[tuple[int, tuple[float, float, float]]]]]


def animate(arm, action: Action) -> tuple[int, int]:
    """Key ``action`` on the armature's pose bones; the scene's frame range it spans."""
    frames = []
    for name, paths in action.items():
        bone = arm.pose.bones[name]
        bone.rotation_mode = "XYZ"
        for path, keys in paths.items():
            for frame, value in keys:
                setattr(bone, path, value)
                bone.keyframe_insert(path, frame=frame)
                frames.append(frame)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = min(frames), max(frames)
    scene.frame_set(scene.frame_start)
    return scene.frame_start, scene.frame_end


@dataclass(frozen=True)
class UsdTarget:
    """Where and how ``export`` writes the USD: ``up`` "Y" turns the stage y-up (forward
    -Z, as the FBX), None keeps Blender's z-up; ``units`` is ``convert_scene_units``."""

    path: Path
    up: str | None = None
    units: str = "METERS"


UNIT_SCALES = {"METERS": 1.0, "CENTIMETERS": 100.0}  # stage units per Blender metre


def usd_file(out: Path, name: str) -> Path:
    """The USD fixture ``name`` of the FBX folder ``out``: in the ``usd`` folder beside it."""
    folder = out.parent / "usd"
    folder.mkdir(parents=True, exist_ok=True)
    return folder / name


def write_usd(target: UsdTarget) -> np.ndarray:
    """Write the scene (its armatures, skins and animation) to ``target``; (4, 4) Blender
    world -> the stage's world."""
    bpy.ops.wm.usd_export(
        filepath=str(target.path),
        export_animation=True,
        export_armatures=True,
        only_deform_bones=False,
        export_materials=False,
        generate_preview_surface=False,
        export_uvmaps=False,
        export_normals=False,
        export_mesh_colors=False,
        export_lights=False,
        export_cameras=False,
        author_blender_name=False,
        export_custom_properties=False,
        convert_orientation=target.up is not None,
        export_global_forward_selection="NEGATIVE_Z",
        export_global_up_selection=target.up or "Z",
        convert_scene_units=target.units,
    )
    axes = np.eye(4)
    if target.up is not None:
        axes = np.array(axis_conversion(to_forward="-Z", to_up=target.up).to_4x4())
    return np.diag([UNIT_SCALES[target.units]] * 3 + [1.0]) @ axes


def turn_bones(arm, rotations: dict[str, tuple[float, float, float]]) -> None:
    """Pose the named bones by XYZ Euler angles (radians) and re-evaluate the scene."""
    for name, angles in rotations.items():
        bone = arm.pose.bones[name]
        bone.rotation_mode = "XYZ"
        bone.rotation_euler = Euler(angles, "XYZ")
    bpy.context.view_layer.update()


def export(
    arm,
    rotations: dict[str, tuple[float, float, float]],
    path: Path,
    action: Action | None = None,
    frames: tuple[int, ...] = (),
    usd: UsdTarget | None = None,
) -> None:
    """Write ``path`` (.fbx, at rest, with ``action`` baked if given) and its .npz (rest,
    posed by ``rotations``, and the action's points at ``frames``); and ``usd``'s file
    with its .npz (rest and the action's points) if given."""
    bpy.context.view_layer.update()
    rest_points, rest_bones = snapshot(arm)
    turn_bones(arm, rotations)
    posed_points, posed_bones = snapshot(arm)
    for bone in arm.pose.bones:  # back to rest before the file is written
        bone.rotation_euler = Euler((0, 0, 0), "XYZ")
    arrays = {"C": np.array(axis_conversion(to_forward=AXIS_FORWARD, to_up=AXIS_UP).to_4x4())}
    if action:
        animate(arm, action)
    bpy.context.view_layer.update()
    write_fbx(path, bool(action))
    usd_arrays = {} if usd is None else {"C": write_usd(usd)}
    both = {f"rest/{k}": v for k, v in rest_points.items()}
    if action:
        scene = bpy.context.scene
        both["fps"] = np.array(scene.render.fps / scene.render.fps_base)
        both["frames"] = np.array(frames, dtype=np.float64)
        for k, frame in enumerate(frames):
            scene.frame_set(frame)
            both.update({f"anim/{k}/{o}": v for o, v in snapshot(arm)[0].items()})
    for prefix, values in (
        ("posed", posed_points),
        ("bone_rest", rest_bones),
        ("bone_posed", posed_bones),
    ):
        arrays.update({f"{prefix}/{k}": v for k, v in values.items()})
    np.savez_compressed(path.with_suffix(".npz"), **arrays, **both)
    if usd is not None:
        np.savez_compressed(usd.path.with_suffix(".npz"), **usd_arrays, **both)


def write_fbx(path: Path, animated: bool) -> None:
    bpy.ops.export_scene.fbx(
        filepath=str(path),
        axis_forward=AXIS_FORWARD,
        axis_up=AXIS_UP,
        apply_scale_options="FBX_SCALE_UNITS",
        bake_anim=animated,
        bake_anim_use_nla_strips=False,
        bake_anim_use_all_actions=False,
        bake_anim_step=1.0,
        bake_anim_simplify_factor=0.0,
        add_leaf_bones=False,
        use_armature_deform_only=False,
    )


CHAIN = [("b0", (0, 0, 0), (0, 0, 1), None), ("b1", (0, 0, 1), (0, 0, 2), "b0")]
CHAIN.append(("b2", (0, 0, 2), (0, 0, 3), "b1"))
SPANS = [("b0", 0.0, 1.0), ("b1", 1.0, 2.0), ("b2", 2.0, 3.0)]
POSE = {"b0": (0.2, 0.0, 0.1), "b1": (0.6, 0.1, 0.0), "b2": (-0.4, 0.0, 0.3)}
ZERO = (0.0, 0.0, 0.0)
# b0 moves and turns, b1 turns through three keys, b2 grows (uniformly: a leaf).
CHAIN_ACTION: Action = {
    "b0": {
        "location": [(1, ZERO), (16, (0.0, 0.3, 0.1))],
        "rotation_euler": [(1, ZERO), (9, (0.2, 0.0, 0.3))],
    },
    "b1": {"rotation_euler": [(1, ZERO), (6, (0.7, 0.1, 0.0)), (16, (-0.4, 0.3, 0.2))]},
    "b2": {"scale": [(1, (1.0, 1.0, 1.0)), (16, (1.3, 1.3, 1.3))]},
}
# Frames to compare: the start, two between keys on Bezier segments, the end.
CHAIN_FRAMES = (1, 4, 11, 16)


def chain(out: Path) -> None:
    reset()
    arm = armature("Rig", CHAIN)
    skin(ribbon("Ribbon", (0.0, 3.0), 0.2, 12, 2), arm, SPANS, 2)
    usd = UsdTarget(usd_file(out, "chain.usda"))
    export(arm, POSE, out / "chain.fbx", CHAIN_ACTION, CHAIN_FRAMES, usd)


MIXAMO = "mixamorig:"  # Mixamo's bone name prefix


def mixamo(out: Path) -> None:
    """Mixamo's layout: an "Armature" object scaled 0.01 and turned 90 degrees about x,
    bones and mesh in centimetres under it (the mesh is 0.8 m tall in the world)."""
    reset()
    hips, spine, head = (MIXAMO + name for name in ("Hips", "Spine", "Head"))
    bones = [(hips, (0, 90, 0), (0, 110, 0), None), (spine, (0, 110, 0), (0, 140, 0), hips)]
    bones.append((head, (0, 140, 0), (0, 170, 0), spine))
    arm = armature("Armature", bones)
    arm.scale = (0.01, 0.01, 0.01)
    arm.rotation_euler = (math.pi / 2, 0, 0)
    spans = [(hips, 90.0, 110.0), (spine, 110.0, 140.0), (head, 140.0, 170.0)]
    skin(ribbon("Body", (90.0, 170.0), 20.0, 16, 1), arm, spans, 1)
    action: Action = {
        hips: {"location": [(1, ZERO), (12, (0.0, 5.0, 10.0))]},
        spine: {"rotation_euler": [(1, ZERO), (7, (0.4, 0.0, 0.3)), (12, (0.1, -0.3, 0.0))]},
    }
    export(
        arm,
        {hips: (0.1, 0.2, 0.0), spine: (0.5, 0.0, 0.2), head: (0.0, 0.4, -0.3)},
        out / "mixamo.fbx",
        action,
        (1, 3, 9, 12),
        UsdTarget(usd_file(out, "mixamo.usda"), up="Y", units="CENTIMETERS"),
    )


# The chain's action with b2 turning, not growing: UsdSkel keeps scales as half3, and
# Blender 5.0's USD writes none at an action's first and last frames.
PROP_ACTION: Action = {
    **CHAIN_ACTION,
    "b2": {"rotation_euler": [(1, ZERO), (12, (0.5, -0.2, 0.4)), (16, (0.3, 0.0, 0.6))]},
}


def prop(out: Path) -> None:
    """The chain holding a rigid cube parented to its last bone and a rigid base parented
    to the armature object, with PROP_ACTION; the ribbon's top row has no weights."""
    reset()
    arm = armature("Rig", CHAIN)
    skin(ribbon("Ribbon", (0.0, 3.0), 0.2, 12, 2), arm, SPANS, 2, bare=2.9)
    box = cube("Prop", 0.2)
    box.parent, box.parent_type, box.parent_bone = arm, "BONE", "b2"
    base = cube("Base", 0.4)
    base.parent = arm
    bpy.context.view_layer.update()
    box.matrix_world = Matrix.Translation((0.3, 0.0, 2.5))
    base.matrix_world = Matrix.Translation((-0.4, 0.1, 0.2)) @ Matrix.Rotation(0.3, 4, "Z")
    usd = UsdTarget(usd_file(out, "prop.usda"))
    export(arm, POSE, out / "prop.fbx", PROP_ACTION, CHAIN_FRAMES, usd)


def posed_prop(out: Path) -> None:
    """The prop character written while posed, as Blender writes a character imported
    from glTF (whose nodes' own pose is no rest): the bones' bind pose is their rest,
    but the file's bind pose lists the cube (it has shape keys) at its posed world. The .npz
    holds ``C``, ``rest/<object>`` (pose cleared) and ``posed/<object>`` (the pose the
    file's default transforms hold)."""
    reset()
    arm = armature("Rig", CHAIN)
    skin(ribbon("Ribbon", (0.0, 3.0), 0.2, 12, 2), arm, SPANS, 2)
    # As Blender imports RobotExpressive's head: a mesh with shape keys under an empty
    # that hangs from a bone. The exporter lists a mesh with shape keys in the bind pose.
    holder = bpy.data.objects.new("Holder", None)
    bpy.context.scene.collection.objects.link(holder)
    holder.parent, holder.parent_type, holder.parent_bone = arm, "BONE", "b2"
    box = cube("Prop", 0.2)
    box.parent = holder
    box.shape_key_add(name="Basis")
    box.shape_key_add(name="Squash").data[0].co.z -= 0.05
    bpy.context.view_layer.update()
    holder.matrix_world = Matrix.Translation((0.2, 0.0, 2.4))
    box.matrix_world = Matrix.Translation((0.3, 0.0, 2.5))
    bpy.context.view_layer.update()
    rest_points, _ = snapshot(arm)
    turn_bones(arm, POSE)
    posed_points, _ = snapshot(arm)
    write_fbx(out / "posed_prop.fbx", animated=False)
    arrays = {"C": np.array(axis_conversion(to_forward=AXIS_FORWARD, to_up=AXIS_UP).to_4x4())}
    arrays.update({f"rest/{k}": v for k, v in rest_points.items()})
    arrays.update({f"posed/{k}": v for k, v in posed_points.items()})
    np.savez_compressed(out / "posed_prop.npz", **arrays)


def z_up(out: Path) -> None:
    """The chain written with Blender's own axes (``axis_up="Z"``, as 3ds Max and
    Blender-to-Unreal files are): the file's axis settings say +Z is up. The .npz holds
    ``C`` (the identity here) and ``rest/<object>``."""
    reset()
    arm = armature("Rig", CHAIN)
    skin(ribbon("Ribbon", (0.0, 3.0), 0.2, 12, 2), arm, SPANS, 2)
    bpy.context.view_layer.update()
    rest_points, _ = snapshot(arm)
    bpy.ops.export_scene.fbx(
        filepath=str(out / "z_up.fbx"),
        axis_forward="Y",
        axis_up="Z",
        apply_scale_options="FBX_SCALE_UNITS",
        bake_anim=False,
        add_leaf_bones=False,
    )
    arrays = {"C": np.array(axis_conversion(to_forward="Y", to_up="Z").to_4x4())}
    arrays.update({f"rest/{k}": v for k, v in rest_points.items()})
    np.savez_compressed(out / "z_up.npz", **arrays)


# --- Model1, small ---

Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # y-up data -> Blender's
MODEL_RATIO = 0.05  # of Model1's faces the decimation keeps: about 670 vertices


def read_model1(stem: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Model1's (J, 3) joint positions and (J,) parents, its (n, 3) points and (T, 3)
    faces, (n, J) weights (column 0, the root's, zero), turned z-up."""
    skel = np.loadtxt(stem.with_suffix(".skel"), ndmin=2)
    parents = skel[:, 3].astype(int)
    heads = skel[:, :3].copy()
    for j, parent in enumerate(parents):  # parents come first: offsets add up
        if parent >= 0:
            heads[j] += heads[parent]
    points, faces = [], []
    for line in stem.with_suffix(".obj").read_text().splitlines():
        fields = line.split()
        if fields and fields[0] == "v":
            points.append([float(x) for x in fields[1:4]])
        elif fields and fields[0] == "f":
            faces.append([int(f.split("/")[0]) - 1 for f in fields[1:]])
    attach = np.loadtxt(stem.with_suffix(".attach"), ndmin=2)
    weights = np.hstack([np.zeros((len(attach), 1)), attach])
    return heads @ Z_UP.T, parents, np.array(points) @ Z_UP.T, np.array(faces), weights


def bone_tail(j: int, heads: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Where bone j points: the mean of its children that lie apart from it, else its
    first (coincident) child's tail, else (a leaf) on along half its parent bone."""
    children = [int(c) for c in np.flatnonzero(parents == j)]
    apart = [c for c in children if np.linalg.norm(heads[c] - heads[j]) > 1e-6]
    if apart:
        return heads[apart].mean(axis=0)
    if children:
        return bone_tail(children[0], heads, parents)
    parent = parents[j]
    return heads[j] + 0.5 * (bone_tail(parent, heads, parents) - heads[parent])


def decimated(name: str, points: np.ndarray, faces: np.ndarray, ratio: float):
    """A mesh object of ``points`` and ``faces``, Blender's collapse decimation applied."""
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(points.tolist(), [], faces.tolist())
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    modifier = obj.modifiers.new("Decimate", "DECIMATE")
    modifier.ratio = ratio
    bpy.ops.object.modifier_apply(modifier=modifier.name)
    return obj


def nearest_weights(obj, arm, points: np.ndarray, weights: np.ndarray, names: list[str]) -> None:
    """Each vertex of ``obj`` weighted as the nearest of the original ``points``, the row
    normalised: Blender divides by the sum when it deforms, its FBX keeps the weights
    given (Model1's rows are off 1 by up to 4e-4)."""
    weights = weights / weights.sum(axis=1, keepdims=True)
    tree = KDTree(len(points))
    for k, point in enumerate(points):
        tree.insert(point.tolist(), k)
    tree.balance()
    groups = [obj.vertex_groups.new(name=name) for name in names]
    for vertex in obj.data.vertices:
        _co, nearest, _distance = tree.find(vertex.co)
        for j in np.flatnonzero(weights[nearest]):
            groups[j].add([vertex.index], float(weights[nearest, j]), "REPLACE")
    obj.parent = arm
    obj.modifiers.new("Armature", "ARMATURE").object = arm


MODEL_ACTION: Action = {
    "joint_0": {"location": [(1, ZERO), (16, (0.0, 0.05, 0.03))]},
    "joint_1": {"rotation_euler": [(1, ZERO), (8, (0.2, 0.0, 0.1)), (16, (-0.1, 0.2, 0.0))]},
    "joint_5": {"rotation_euler": [(1, ZERO), (10, (0.6, 0.0, 0.2)), (16, (0.3, 0.1, 0.0))]},
    "joint_6": {"rotation_euler": [(1, ZERO), (6, (-0.8, 0.0, 0.0)), (16, (-0.2, 0.0, 0.0))]},
    "joint_13": {"rotation_euler": [(1, ZERO), (9, (0.0, 0.5, 0.7)), (16, (0.2, 0.0, 0.4))]},
    "joint_16": {"rotation_euler": [(1, ZERO), (12, (0.4, -0.3, 0.0)), (16, ZERO)]},
}


def model1_small(out: Path) -> None:
    """Model1 decimated (see the module's notes), y-up in both files."""
    reset()
    data = Path(os.environ.get("RIGSCOPE_DATA", Path(__file__).parents[2] / "shared/data/models"))
    heads, parents, points, faces, weights = read_model1(data / "Model1")
    names = [f"joint_{j}" for j in range(len(heads))]
    bones = [
        (
            names[j],
            tuple(heads[j]),
            tuple(bone_tail(j, heads, parents)),
            None if p < 0 else names[p],
        )
        for j, p in enumerate(parents)
    ]
    arm = armature("Model1", bones, connect=False)
    body = decimated("Body", points, faces, MODEL_RATIO)
    nearest_weights(body, arm, points, weights, names)
    pose = {"joint_5": (0.5, 0.0, 0.3), "joint_13": (0.0, 0.6, 0.5), "joint_1": (0.2, 0.1, 0.0)}
    usd = UsdTarget(usd_file(out, "model1_small.usdc"), up="Y")
    export(arm, pose, out / "model1_small.fbx", MODEL_ACTION, (1, 4, 10, 13, 16), usd)


# --- shape keys, a DQS skin, a skeleton without a mesh ---


def shapes(out: Path) -> None:
    """The chain with two shape keys on its ribbon: "Bulge" at 0.4 (limited by a vertex
    group, so its FBX weights vary per point) and "Wave" at 0 at rest, keyed 0 -> 1 ->
    0.3 alongside the chain's action (a DeformPercent curve)."""
    reset()
    arm = armature("Rig", CHAIN)
    body = ribbon("Ribbon", (0.0, 3.0), 0.2, 12, 2)
    skin(body, arm, SPANS, 2)
    heights = np.array([v.co[2] for v in body.data.vertices])
    mask = body.vertex_groups.new(name="BulgeMask")
    for v, h in enumerate(heights):
        mask.add([v], float(min(1.0, h / 2.0)), "REPLACE")
    body.shape_key_add(name="Basis")
    for name, value, move in (
        ("Bulge", 0.4, lambda co, h: (co[0] * 1.8, co[1] + 0.15 * math.sin(2 * h), co[2])),
        ("Wave", 0.0, lambda co, h: (co[0] + 0.2 * math.sin(3 * h), co[1], co[2] + 0.1)),
    ):
        key = body.shape_key_add(name=name)
        for point, h in zip(key.data, heights, strict=True):
            point.co = move(point.co, h)
        key.value = value
    body.data.shape_keys.key_blocks["Bulge"].vertex_group = "BulgeMask"
    wave = body.data.shape_keys.key_blocks["Wave"]
    for frame, value in ((1, 0.0), (8, 1.0), (16, 0.3)):
        wave.value = value
        wave.keyframe_insert("value", frame=frame)
    bpy.context.scene.frame_set(1)  # the keyed value, not the last one set, at rest
    export(arm, POSE, out / "shapes.fbx", CHAIN_ACTION, CHAIN_FRAMES)


def _fbx_skin_type(kind: bytes):
    """A context in which Blender's exporter gives each Skin deformer a SkinningType
    (FBX 7's "Linear", "Rigid", "DualQuaternion", "Blend"; Blender writes none): after
    its Link_DeformAcuracy, through the exporter's own element writer."""
    import contextlib

    from io_scene_fbx import export_fbx_bin

    @contextlib.contextmanager
    def patched():
        original = export_fbx_bin.elem_data_single_float64

        def write(elem, name, value):
            made = original(elem, name, value)
            if name == b"Link_DeformAcuracy":
                export_fbx_bin.elem_data_single_string(elem, b"SkinningType", kind)
            return made

        export_fbx_bin.elem_data_single_float64 = write
        try:
            yield
        finally:
            export_fbx_bin.elem_data_single_float64 = original

    return patched()


def dqs(out: Path) -> None:
    """The chain skinned with Blender's "Preserve Volume" (dual quaternions) and a pose
    that twists, written with SkinningType "DualQuaternion": ``posed/`` is Blender's DQS."""
    reset()
    arm = armature("Rig", CHAIN)
    body = ribbon("Ribbon", (0.0, 3.0), 0.6, 12, 2)
    skin(body, arm, SPANS, 2)
    body.modifiers["Armature"].use_deform_preserve_volume = True
    twist = {"b0": (0.3, 0.0, 0.2), "b1": (0.9, 0.2, 1.4), "b2": (-0.6, 0.3, -1.2)}
    with _fbx_skin_type(b"DualQuaternion"):
        export(arm, twist, out / "dqs.fbx")


CLIP_BONES = [
    ("mixamorig:Hips", (0, 100, 0), (0, 115, 0), None),
    ("mixamorig:Spine", (0, 115, 0), (0, 150, 10), "mixamorig:Hips"),
    ("mixamorig:Head", (0, 150, 10), (0, 185, 5), "mixamorig:Spine"),
    ("mixamorig:Tail", (0, 185, 5), (0, 185, -20), "mixamorig:Head"),
]


def mixamo_clip(out: Path) -> None:
    """A Mixamo animation "without skin": an armature scaled 0.01 and turned as in
    ``mixamo`` with no mesh, its bones named ``mixamorig:`` + the mixamo fixture's (and
    a Tail it lacks), longer and bent otherwise. Besides ``export``'s arrays,
    ``anim_bones/<k>/<bone>`` (4, 4): each bone's world matrix at ``frames[k]``."""
    reset()
    arm = armature("Armature", CLIP_BONES)
    arm.scale = (0.01, 0.01, 0.01)
    arm.rotation_euler = (math.pi / 2, 0, 0)
    action: Action = {
        "mixamorig:Hips": {
            "location": [(1, ZERO), (12, (0.0, 8.0, 15.0))],
            "rotation_euler": [(1, ZERO), (8, (0.0, 0.5, 0.2))],
        },
        "mixamorig:Spine": {
            "rotation_euler": [(1, ZERO), (6, (0.5, 0.1, 0.3)), (12, (0.2, -0.4, 0.0))]
        },
        "mixamorig:Head": {"rotation_euler": [(1, ZERO), (12, (-0.3, 0.6, 0.1))]},
        "mixamorig:Tail": {"rotation_euler": [(1, ZERO), (12, (0.0, 0.0, 0.8))]},
    }
    frames = (1, 3, 8, 12)
    path = out / "mixamo_clip.fbx"
    export(arm, {}, path, action, frames)
    arrays = dict(np.load(path.with_suffix(".npz")))
    for k, frame in enumerate(frames):
        bpy.context.scene.frame_set(frame)
        arrays.update({f"anim_bones/{k}/{b}": m for b, m in snapshot(arm)[1].items()})
    np.savez_compressed(path.with_suffix(".npz"), **arrays)


MODEL_BONES, MODEL_RINGS, MODEL_AROUND = 18, 1_667, 8  # 13,336 vertices


def tube(name: str, length: float, rings: int, around: int, radius: float = 0.3):
    """A closed tube of quads along z from 0 to ``length``: ``rings`` rings of
    ``around`` points, the radius wavering (not a plain cylinder)."""
    heights = np.linspace(0.0, length, rings)
    angles = np.linspace(0.0, 2 * np.pi, around, endpoint=False)
    r = radius * (1.0 + 0.2 * np.sin(heights * 3.0))[:, None]
    verts = np.stack(
        [r * np.cos(angles), r * np.sin(angles), np.repeat(heights[:, None], around, 1)], -1
    ).reshape(-1, 3)
    a = np.arange(around)
    b = (a + 1) % around
    ring = np.arange(rings - 1)[:, None] * around
    faces = np.stack([ring + a, ring + b, ring + around + b, ring + around + a], -1)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts.tolist(), [], faces.reshape(-1, 4).tolist())
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def model_sized(out: Path) -> None:
    """The benchmark's FBX: Model1's size (13,336 vertices, 18 bones), at rest, no .npz."""
    reset()
    bones = [
        (f"bone{k}", (0, 0, k), (0, 0, k + 1), None if k == 0 else f"bone{k - 1}")
        for k in range(MODEL_BONES)
    ]
    arm = armature("Rig", bones)
    body = tube("Body", float(MODEL_BONES), MODEL_RINGS, MODEL_AROUND)
    spans = [(f"bone{k}", float(k), float(k + 1)) for k in range(MODEL_BONES)]
    skin(body, arm, spans, 2)
    bpy.context.view_layer.update()
    bpy.ops.export_scene.fbx(
        filepath=str(out / "model_sized.fbx"),
        axis_forward=AXIS_FORWARD,
        axis_up=AXIS_UP,
        apply_scale_options="FBX_SCALE_UNITS",
        bake_anim=False,
        add_leaf_bones=False,
        use_armature_deform_only=False,
    )


if __name__ == "__main__":
    folder = Path(sys.argv[1] if len(sys.argv) > 1 else "tests/data/fbx")
    folder.mkdir(parents=True, exist_ok=True)
    makers = {"chain": chain, "mixamo": mixamo, "prop": prop, "model_sized": model_sized}
    makers["model1_small"] = model1_small
    makers.update(shapes=shapes, dqs=dqs, mixamo_clip=mixamo_clip, posed_prop=posed_prop, z_up=z_up)
    for name in sys.argv[2:] or makers:  # the fixtures named, else all
        makers[name](folder)
