"""Skinned glTF 2.0 rigs (.gltf and .glb) as Rigs, as the specification defines them.

- By default the rig is the whole scene (``scene``, else scene 0, else every root):
  every mesh node, skinned by its own skin or, without one, rigidly with its node
  (weight 1 on that node: world = G_node v). ``skin=K`` reads only skin K's meshes.
- The skeleton holds the skins' joints, the first skin's in its order (so weight
  column j is ``skins[K].joints[j]`` when one skin is read), the rigid parts' nodes,
  then every ancestor up to the scene root: the joints' world transforms include
  them (glTF issue #1784). All but the skins' joints are marked ``is_joint = False``
  (a rigid part's node carries the part's weight). Several roots (a static mesh
  beside the armature) get one node of ours above them, "scene".
- Each skin keeps its own inverse bind matrices: ``gltf_scene.bind`` moves a skin's
  points where its matrices differ from the rig's by one offset, or gives it binding
  nodes (children of the joints, named "j1 (skin 2)") where they differ joint by joint.
  ``rig.source_nodes`` is -1 for those nodes of ours.
- The skinned mesh node's own transform is ignored (spec 3.7.3); every mesh node and
  each of its primitives is merged into one Mesh whose ``parts`` remember them.
  Strips and fans become triangles; points and lines add their vertices (skinned and
  coloured like any) but no faces.
- Default morph weights (the node's, else the mesh's) are applied before skinning; the
  targets' offsets stay on the rig (``rig.morph_targets``) for animated weights.
- Skinning is ``sum_j w_j * G_joint_j * IBM_j * v``: G from the node graph, the IBMs from
  the file (identity when absent).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..model.rig import Rig
from .gltf_container import GltfDocument
from .gltf_nodes import read_nodes
from .gltf_primitives import MeshReader
from .gltf_scene import SceneRig

GLTF_SUFFIXES = (".gltf", ".glb")
SUPPORTED_REQUIRED_EXTENSIONS = {"KHR_mesh_quantization"}


@dataclass(frozen=True)
class GltfSkin:
    """One skin of a file: its index (None: the whole scene), name, joint count and
    skinned vertex count; ``skeleton``: the lowest index of the skins it shares joints
    with, directly or through others (skins of one skeleton), None for the scene."""

    index: int | None
    name: str
    num_joints: int
    num_vertices: int
    skeleton: int | None = None


def gltf_skins(path: str | os.PathLike) -> list[GltfSkin]:
    """What a .gltf or .glb offers to open: first the whole scene (index None: every
    mesh node, its joints and rigid parts' nodes counted), then each skin. Raises
    RigFormatError."""
    return _Reader(GltfDocument(path)).skins()


def read_gltf(path: str | os.PathLike, skin: int | None = None) -> Rig:
    """The rig of skin ``skin``'s meshes, or by default of the whole scene: every mesh
    node, skinned or rigid (see the module's notes).

    Raises RigFormatError naming the file and the JSON location at fault.
    """
    return _Reader(GltfDocument(path)).rig(skin)


class _Reader:
    """A file's skins and scene, and the rig of one or all; the node graph and the meshes
    are read by ``gltf_nodes`` and ``gltf_primitives``."""

    def __init__(self, doc: GltfDocument) -> None:
        self.doc = doc
        required = doc.get(doc.json, "extensionsRequired", list, "", [])
        for k, name in enumerate(required):
            if name not in SUPPORTED_REQUIRED_EXTENSIONS:
                raise doc.error(
                    f"extensionsRequired[{k}]", f"the extension {name!r} is not supported"
                )
        self.nodes = read_nodes(doc)
        self.node_specs = doc.items("nodes")
        quantized = "KHR_mesh_quantization" in required
        self.meshes = MeshReader(doc, quantized, self.node_specs)
        self._joint_lists: dict[int, list[int]] = {}
        self._skin_ibms: dict[int, np.ndarray] = {}
        self._mesh_node_list: list[tuple[int, int, int | None]] | None = None

    # --- skins and meshes ------------------------------------------------------------

    def skins(self) -> list[GltfSkin]:
        """The whole scene (index None), then every skin of the file. Linear in nodes,
        meshes and primitives."""
        doc = self.doc
        by_skin: dict[int | None, list[int]] = {}
        for _node, mesh, skin in self._mesh_nodes():
            by_skin.setdefault(skin, []).append(mesh)
        scene = self._scene_parts()
        if not scene:
            raise doc.error(None, "the scene has no mesh node: there is nothing to show")
        scene_joints = {n for _, _, skin in scene if skin is not None for n in self.joints(skin)}
        scene_joints.update(node for node, _, skin in scene if skin is None)
        out = [
            GltfSkin(
                None,
                "the whole scene",
                len(scene_joints),
                sum(self.meshes.vertex_count(mesh) for _, mesh, _ in scene),
            )
        ]
        skins = doc.items("skins")
        groups = self._skeletons(len(skins))
        for index, spec in enumerate(skins):
            name = doc.get(spec, "name", str, f"skins[{index}]", f"skin {index}")
            vertices = sum(self.meshes.vertex_count(mesh) for mesh in by_skin.get(index, []))
            out.append(GltfSkin(index, name, len(self.joints(index)), vertices, groups[index]))
        return out

    def _skeletons(self, count: int) -> list[int]:
        """Each skin's skeleton: the lowest skin index it shares joints with, directly or
        through other skins (a union-find over the joints, linear in them)."""
        group = list(range(count))

        def find(skin: int) -> int:
            while group[skin] != skin:
                group[skin] = group[group[skin]]
                skin = group[skin]
            return skin

        owner: dict[int, int] = {}
        for skin in range(count):
            for joint in self.joints(skin):
                other = owner.setdefault(joint, skin)
                a, b = find(skin), find(other)
                group[max(a, b)] = min(a, b)
        return [find(skin) for skin in range(count)]

    def joints(self, skin: int) -> list[int]:
        if skin in self._joint_lists:
            return self._joint_lists[skin]
        doc, where = self.doc, f"skins[{skin}]"
        joints = doc.get(doc.items("skins")[skin], "joints", list, where)
        if not joints:
            raise doc.error(f"{where}.joints", "a skin needs at least one joint")
        for k, joint in enumerate(joints):
            if isinstance(joint, bool) or not isinstance(joint, int):
                raise doc.error(f"{where}.joints[{k}]", f"{joint!r:.40} is not a node index")
            if not 0 <= joint < len(self.nodes):
                raise doc.error(f"{where}.joints[{k}]", f"{joint} is not a node index")
        if len(set(joints)) != len(joints):
            raise doc.error(f"{where}.joints", "a node is listed twice")
        self._joint_lists[skin] = joints
        return joints

    def _mesh_nodes(self) -> list[tuple[int, int, int | None]]:
        """(node, mesh, skin or None) of every node that draws a mesh, in node order:
        one pass over the nodes, kept."""
        if self._mesh_node_list is None:
            doc, found = self.doc, []
            for index, spec in enumerate(self.node_specs):
                where = f"nodes[{index}]"
                skin = doc.index(spec, "skin", "skins", where, None)
                if "mesh" in spec:
                    found.append((index, doc.index(spec, "mesh", "meshes", where), skin))
            self._mesh_node_list = found
        return self._mesh_node_list

    def _scene_parts(self) -> list[tuple[int, int, int | None]]:
        """The mesh nodes of the scene shown: ``scene``, else scene 0, else every root's
        tree (spec 3.5.1), in node order."""
        doc = self.doc
        scenes = doc.items("scenes")
        if scenes:
            scene = doc.index(doc.json, "scene", "scenes", "", 0)
            where = f"scenes[{scene}]"
            roots = doc.get(scenes[scene], "nodes", list, where, [])
            for k, root in enumerate(roots):
                if isinstance(root, bool) or not isinstance(root, int):
                    raise doc.error(f"{where}.nodes[{k}]", f"{root!r:.40} is not a node index")
                if not 0 <= root < len(self.nodes):
                    raise doc.error(f"{where}.nodes[{k}]", f"{root} is not a node index")
        else:
            roots = [n for n, node in enumerate(self.nodes) if node.parent == -1]
        children: list[list[int]] = [[] for _ in self.nodes]
        for n, node in enumerate(self.nodes):
            if node.parent != -1:
                children[node.parent].append(n)
        shown = np.zeros(len(self.nodes), bool)
        stack = list(roots)
        while stack:
            n = stack.pop()
            if not shown[n]:
                shown[n] = True
                stack.extend(children[n])
        return [part for part in self._mesh_nodes() if shown[part[0]]]

    def rig(self, skin: int | None) -> Rig:
        """Skin ``skin``'s mesh nodes, or (None) every mesh node of the scene."""
        doc = self.doc
        if skin is None:
            parts = self._scene_parts()
            if not parts:
                raise doc.error(None, "the scene has no mesh node: there is nothing to show")
        else:
            count = len(doc.items("skins"))
            if not 0 <= skin < count:
                raise doc.error(None, f"there is no skin {skin}: the file has {count}")
            parts = [part for part in self._mesh_nodes() if part[2] == skin]
            if not parts:
                raise doc.error(f"skins[{skin}]", "no mesh node uses this skin")
        read = [
            self.meshes.part(node, mesh, skin, len(self.joints(skin)) if skin is not None else 1)
            for node, mesh, skin in parts
        ]
        return SceneRig(self, read).rig()

    def skin_ibms(self, skin: int) -> np.ndarray:
        """Skin ``skin``'s (K, 4, 4) inverse bind matrices (identity when absent), read
        and checked once: every mesh node of the skin asks (three.js writes hundreds)."""
        if skin not in self._skin_ibms:
            ibms = self._read_skin_ibms(skin)
            ibms.flags.writeable = False  # shared by the skin's parts
            self._skin_ibms[skin] = ibms
        return self._skin_ibms[skin]

    def _read_skin_ibms(self, skin: int) -> np.ndarray:
        doc, where = self.doc, f"skins[{skin}]"
        spec = doc.items("skins")[skin]
        count = len(self.joints(skin))
        if "inverseBindMatrices" not in spec:
            return np.repeat(np.eye(4)[None], count, axis=0)  # the spec's default
        accessor = doc.index(spec, "inverseBindMatrices", "accessors", where)
        given = doc.accessor(accessor)
        if given.shape[1:] != (4, 4) or len(given) < count:
            raise doc.error(
                f"{where}.inverseBindMatrices",
                f"expected {count} MAT4, got {len(given)} of shape {given.shape[1:]}",
            )
        ibms = np.array(given[:count], dtype=np.float64)
        if not np.allclose(ibms[:, 3], [0.0, 0.0, 0.0, 1.0], atol=1e-6):
            raise doc.error(f"{where}.inverseBindMatrices", "last rows must be 0 0 0 1")
        ibms[:, 3] = [0.0, 0.0, 0.0, 1.0]
        if not np.all(np.isfinite(ibms)):
            raise doc.error(f"{where}.inverseBindMatrices", "must be finite")
        if np.any(np.abs(np.linalg.det(ibms[:, :3, :3])) < 1e-30):
            raise doc.error(f"{where}.inverseBindMatrices", "a matrix is singular")
        return ibms

    def node_name(self, node: int) -> str:
        name = self.node_specs[node].get("name")
        return name if isinstance(name, str) and name else f"node {node}"


# This module's entries of the rig loaders (``rig_files.RIG_LOADERS``), by suffix.
RIG_LOADERS = dict.fromkeys(GLTF_SUFFIXES, read_gltf)


def is_gltf(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a .gltf or .glb file (by its suffix, any case)."""
    return os.fspath(path).lower().endswith(GLTF_SUFFIXES)
