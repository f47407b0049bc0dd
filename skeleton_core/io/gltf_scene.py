"""The parts of a glTF scene bound to one skeleton with one inverse bind matrix per node.

A part is one mesh node. A skinned one has its skin's joints and inverse bind matrices
(spec 3.7.3: ``sum_j w_j G_j IBM_sj v``); a rigid one is a one-joint skin on its own
node whose IBM is the identity (``G_node v``). Two parts may bind the same node with
different matrices (three.js writes ``IBM = boneInverse @ bindMatrix``, one bind
matrix per mesh), while a Rig holds one IBM per node. So each node takes a reference
IBM_ref_j (from the first part weighting it) and, for part s,

    D_sj = inv(IBM_ref_j) @ IBM_sj.

When D_sj is one matrix D_s for every joint the part weights (within ``SAME_BIND`` of
the part's size), the part's rest points are moved by D_s (its morph offsets by D_s's
linear part): ``sum_j w_j G_j IBM_ref_j (D_s v)`` is then the spec's value. A joint
where it differs gets a *binding node* instead: a child of the joint with the
identity local transform, so it moves exactly with it, carrying ``IBM_sj inv(D_s)``;
the part's weights on that joint go to it. Either way the skin is exact.

``SceneRig`` builds the Rig of the parts a reader read (``ReadPart``): the skeleton,
the mesh of their moved points, their weights on skeleton columns, morph targets.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..model.mesh import Mesh, MeshPart
from ..model.morph import MorphTargets
from ..model.rig import Rig
from ..model.skeleton import Skeleton
from ..model.skin_weights import Influences
from ..model.transforms import rigid_inverse

# Two bind offsets D are the same when they move no point of the part further apart
# than this, relative to the part's extent: float32 matrices differ by ~1e-7.
SAME_BIND = 5e-7


@dataclass
class Part:
    """One mesh node's binding. ``joints``: the file nodes its joint indices name
    (rigid: ``[node]``); ``ibms``: (K, 4, 4); ``weighted``: the joint indices that carry
    weight; ``extent``: the largest |v| of its points; ``default``: (4, 4), the move
    of its points when no node it weights has a reference yet."""

    node: int
    skin: int | None
    joints: list[int]
    ibms: np.ndarray
    weighted: np.ndarray
    extent: float
    default: np.ndarray


@dataclass
class Bindings:
    """What ``bind`` decided: per part its move ``moves[s]`` (4, 4) and its column of
    each joint index ``columns[s]`` (K,); the reference IBM of the nodes given (by
    position), then one (joint position, IBM, part) per binding node appended after
    them, in order."""

    moves: list[np.ndarray] = field(default_factory=list)
    columns: list[np.ndarray] = field(default_factory=list)
    references: dict[int, np.ndarray] = field(default_factory=dict)
    binding_nodes: list[tuple[int, np.ndarray, int]] = field(default_factory=list)


def bind(parts: list[Part], position: dict[int, int], count: int) -> Bindings:
    """Reconcile the parts' bind matrices over skeleton nodes ``position`` (file node ->
    skeleton index; ``count`` of them). Linear in the parts' joints; one batched
    comparison per part."""
    out = Bindings()
    references = out.references
    # Parts of one skin share its matrices: the skin's first move serves them all, and a
    # reference that skin set needs no comparison (the same product, bit for bit).
    skin_moves: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    set_by: dict[int, int | None] = {}
    for s, part in enumerate(parts):
        nodes = np.array([position[n] for n in part.joints], dtype=np.int64)
        weighted = np.asarray(part.weighted, dtype=np.int64)
        if part.skin in skin_moves:
            move, inverse_move = skin_moves[part.skin]
        else:
            known = [k for k in weighted if int(nodes[k]) in references]
            if known:
                move = np.linalg.solve(references[int(nodes[known[0]])], part.ibms[known[0]])
            else:
                move = part.default
            inverse_move = np.linalg.inv(move)
            if part.skin is not None:
                skin_moves[part.skin] = move, inverse_move
        columns = nodes.copy()
        own = part.ibms[weighted] @ inverse_move  # (W, 4, 4): this part's IBMs, moved points
        has = np.array([int(nodes[k]) in references for k in weighted], dtype=bool)
        ours = np.array(
            [part.skin is not None and set_by.get(int(nodes[k])) == part.skin for k in weighted],
            dtype=bool,
        )
        has &= ~ours
        if has.any():  # a skin's joints are distinct nodes: no two share a column
            given = np.stack([references[int(nodes[k])] for k in weighted[has]])
            same = _same(given, own[has], move, part.extent)
            for w in np.flatnonzero(has)[~same]:
                columns[weighted[w]] = count + len(out.binding_nodes)
                out.binding_nodes.append((int(nodes[weighted[w]]), own[w], s))
        for w in np.flatnonzero(~has & ~ours):
            references[int(nodes[weighted[w]])] = own[w]
            set_by[int(nodes[weighted[w]])] = part.skin
        out.moves.append(move)
        out.columns.append(columns)
    for s, part in enumerate(parts):  # nodes listed but weighted by none: the first list
        if part.skin is None:
            continue
        missing = [k for k, node in enumerate(part.joints) if position[node] not in references]
        if missing:
            listed = part.ibms[missing] @ np.linalg.inv(out.moves[s])
            for k, ibm in zip(missing, listed, strict=True):
                references.setdefault(position[part.joints[k]], ibm)
    return out


def _same(references: np.ndarray, own: np.ndarray, move: np.ndarray, extent: float) -> np.ndarray:
    """(W,) bool: whether (W, 4, 4) IBMs ``references`` and ``own`` skin the part's
    moved points alike: the file points (|v| <= extent) moved by ``move`` land apart by
    at most SAME_BIND of the part's extent (in the space of ``references``' inverses)."""
    difference = np.linalg.solve(references, own - references) @ move
    linear = difference[:, :3, :3]  # its Frobenius norm bounds the spectral one from above
    bound = np.sqrt(np.einsum("bij,bij->b", linear, linear)) * extent
    bound += np.linalg.norm(difference[:, :3, 3], axis=1)
    scale = np.linalg.norm(move[:3, :3], 2) * extent + np.linalg.norm(move[:3, 3])
    return bound <= SAME_BIND * max(scale, np.finfo(float).tiny)


@dataclass
class ReadPart:
    """One mesh node as read: (n, 3) points, (T, 3) faces of its own, primitive runs
    (name, vertices, faces), (n, K) joint indices into its skin's list (rigid: all 0)
    and weights, and its morph targets (from vertex 0) or None."""

    node: int
    skin: int | None
    points: np.ndarray
    faces: np.ndarray
    runs: list[tuple[str, int, int]]
    joints: np.ndarray
    weights: np.ndarray
    morph: MorphTargets | None


class SceneRig:
    """The rig of some mesh nodes: the skeleton of every node they bind (skins' joints
    in skin order, rigid parts' nodes, then their ancestors; binding nodes after, and a
    node "scene" above several roots), their points moved by ``gltf_scene.bind``."""

    def __init__(self, reader, parts: list[ReadPart]) -> None:
        # reader: gltf_format's, for the file's nodes (``nodes``, ``node_name``) and
        # skins (``joints``, ``skin_ibms``) and its document's errors.
        self.reader, self.parts = reader, parts

    def rig(self) -> Rig:
        reader, parts = self.reader, self.parts
        nodes, position = self._file_nodes()
        names = [reader.node_name(n) for n in nodes]
        file_nodes = reader.nodes
        parents = [position.get(file_nodes[n].parent, -1) for n in nodes]
        trs = [
            [file_nodes[n].translation for n in nodes],
            [file_nodes[n].rotation for n in nodes],
            [file_nodes[n].scale for n in nodes],
        ]
        is_joint = [self._is_joint(n) for n in nodes]
        source = list(nodes)
        if parents.count(-1) > 1:  # a static mesh beside the armature: one root above
            parents = [len(nodes) if p == -1 else p for p in parents]
            self._append(names, parents, trs, is_joint, source, "scene", -1)
        skeleton = self._skeleton(names, parents, trs, is_joint)  # binding nodes add to it
        rest = skeleton.rest_world_transforms
        first_binding = len(source)
        # One part binds alone: every joint it lists is as good as a weighted one.
        alone = len(parts) == 1
        bound = bind(
            [self._binding(part, rest, position, alone) for part in parts],
            position,
            first_binding,
        )
        for column, _ibm, s in bound.binding_nodes:
            skin = parts[s].skin
            self._append(
                names, parents, trs, is_joint, source, f"{names[column]} (skin {skin})", column
            )
        if bound.binding_nodes:
            skeleton = self._skeleton(names, parents, trs, is_joint)
        ibms = _inverse_rest(skeleton)
        for column, ibm in bound.references.items():
            ibms[column] = ibm
        for k, (_column, ibm, _s) in enumerate(bound.binding_nodes):
            ibms[first_binding + k] = ibm
        ibms[:, 3] = [0.0, 0.0, 0.0, 1.0]
        mesh, influences, morphs = self._mesh(bound, skeleton.num_joints)
        try:
            rig = Rig(skeleton, mesh, influences, reader.doc.path.stem, inverse_bind_matrices=ibms)
        except ValueError as error:
            raise reader.doc.error(None, str(error)) from None
        rig.source_nodes = tuple(source)
        rig.morph_targets = morphs
        return rig

    def _file_nodes(self) -> tuple[list[int], dict[int, int]]:
        """The file nodes of the skeleton, in order, and each one's position."""
        reader, nodes, position = self.reader, [], {}

        def add(node: int) -> None:
            if node not in position:
                position[node] = len(nodes)
                nodes.append(node)

        skins = dict.fromkeys(part.skin for part in self.parts if part.skin is not None)
        for skin in skins:
            for joint in reader.joints(skin):
                add(joint)
        self.joints = set(nodes)
        for part in self.parts:
            if part.skin is None:
                add(part.node)
        for node in list(nodes):
            parent = reader.nodes[node].parent
            while parent != -1 and parent not in position:
                add(parent)
                parent = reader.nodes[parent].parent
        return nodes, position

    def _is_joint(self, node: int) -> bool:
        return node in self.joints

    @staticmethod
    def _append(names, parents, trs, is_joint, source, name: str, parent: int) -> None:
        """A node of ours (not the file's): identity local transform under ``parent``."""
        names.append(name)
        parents.append(parent)
        for values, identity in zip(trs, ([0.0] * 3, [0.0, 0.0, 0.0, 1.0], [1.0] * 3), strict=True):
            values.append(np.array(identity))
        is_joint.append(False)
        source.append(-1)

    @staticmethod
    def _skeleton(names, parents, trs, is_joint) -> Skeleton:
        translations, rotations, scales = (np.array(values) for values in trs)
        return Skeleton(
            translations,
            parents,
            _unique(list(names)),
            rest_rotations=rotations,
            rest_scales=scales,
            is_joint=is_joint,
        )

    def _binding(self, part: ReadPart, rest: np.ndarray, position: dict, alone: bool) -> Part:
        """What ``gltf_scene.bind`` needs of a part: a rigid one is a one-joint skin with
        the identity IBM, whose points move first to their node's rest world place.
        ``alone``: the only part, whose joints need not be sorted into weighted ones
        (``bind`` gives every listed joint its matrix either way)."""
        if part.skin is None:
            joints, ibms, default = [part.node], np.eye(4)[None], rest[position[part.node]]
        else:
            joints, default = self.reader.joints(part.skin), np.eye(4)
            ibms = self.reader.skin_ibms(part.skin)
        if alone:
            weighted = np.arange(len(joints))
        else:
            weighted = np.unique(part.joints[part.weights != 0])
        extent = 0.0  # only compared against other parts' matrices
        if not alone:
            squares = np.einsum("ij,ij->i", part.points, part.points)
            extent = float(np.sqrt(np.max(squares, initial=0)))
        return Part(part.node, part.skin, joints, ibms, weighted, extent, default)

    def _mesh(self, bound: Bindings, num_columns: int):
        """The parts' points moved, faces and runs offset, weights on their columns."""
        points, faces, runs, joint_lists, weight_lists, morphs = [], [], [], [], [], []
        vertex_count = face_count = 0
        for part, move, columns in zip(self.parts, bound.moves, bound.columns, strict=True):
            moved = part.points
            if not np.array_equal(move, np.eye(4)):
                moved = part.points @ move[:3, :3].T + move[:3, 3]
            points.append(moved)
            faces.append(part.faces + vertex_count if vertex_count else part.faces)
            if np.array_equal(columns, np.arange(len(columns))):
                joint_lists.append(part.joints)  # a padding joint beyond is ignored as is
            else:
                # A zero weight may name any joint (padding): clipped, it names a real one.
                joint_lists.append(columns[np.minimum(part.joints, len(columns) - 1)])
            weight_lists.append(part.weights)
            if part.morph is not None:
                deltas = part.morph.deltas
                if not np.array_equal(move[:3, :3], np.eye(3)):
                    deltas = (deltas @ move[:3, :3].T).astype(np.float32)
                morphs.append(
                    replace(
                        part.morph,
                        start=vertex_count,
                        stop=vertex_count + len(moved),
                        deltas=deltas,
                    )
                )
            start, face_start = vertex_count, face_count
            for name, count, triangles in part.runs:
                runs.append(
                    MeshPart(name, start, start + count, face_start, face_start + triangles)
                )
                start, face_start = start + count, face_start + triangles
            vertex_count += len(moved)
            face_count += len(part.faces)
        width = max(j.shape[1] for j in joint_lists)
        influences = Influences(
            joined([padded(j, width) for j in joint_lists]),
            joined([padded(w, width) for w in weight_lists]),
            num_columns,
        )
        # Fresh arrays of ours (decoded, offset or joined): the Mesh may keep them.
        mesh = Mesh(joined(points), joined(faces), runs, copy=False)
        return mesh, influences, tuple(morphs)


def _inverse_rest(skeleton: Skeleton) -> np.ndarray:
    """(J, 4, 4) inverses of the rest world transforms: a node no part weights stays at
    rest, as for any rig without given bind matrices."""
    rest = skeleton.rest_world_transforms
    return np.linalg.inv(rest) if np.any(skeleton.rest_scales != 1) else rigid_inverse(rest)


def joined(arrays: list[np.ndarray]) -> np.ndarray:
    """The arrays one after another (the one array itself when alone: no copy)."""
    return arrays[0] if len(arrays) == 1 else np.concatenate(arrays)


def padded(values: np.ndarray, width: int) -> np.ndarray:
    """(N, K) values widened with zero columns to (N, width)."""
    if values.shape[1] == width:
        return values
    return np.hstack([values, np.zeros((len(values), width - values.shape[1]), values.dtype)])


def _unique(names: list[str]) -> list[str]:
    """Names made unique by numbering repeats ("Bone", "Bone (2)"), so poses match by name."""
    seen: dict[str, int] = {}
    taken = set(names)
    out = []
    for name in names:
        if name not in seen:
            seen[name] = 1
            out.append(name)
            continue
        while True:
            seen[name] += 1
            candidate = f"{name} ({seen[name]})"
            if candidate not in taken:
                break
        taken.add(candidate)
        out.append(candidate)
    return out
