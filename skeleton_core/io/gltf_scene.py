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
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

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
    skeleton index; ``count`` of them). Linear in the parts' joints."""
    out = Bindings()
    references = out.references
    for s, part in enumerate(parts):
        nodes = np.array([position[n] for n in part.joints], dtype=np.int64)
        known = [k for k in part.weighted if int(nodes[k]) in references]
        if known:
            move = np.linalg.solve(references[int(nodes[known[0]])], part.ibms[known[0]])
        else:
            move = part.default
        inverse_move = np.linalg.inv(move)
        columns = nodes.copy()
        for k in part.weighted:
            column = int(nodes[k])
            own = part.ibms[k] @ inverse_move  # this part's IBM for the moved points
            if column not in references:
                references[column] = own
            elif not _same(references[column], own, move, part.extent):
                columns[k] = count + len(out.binding_nodes)
                out.binding_nodes.append((column, own, s))
        out.moves.append(move)
        out.columns.append(columns)
    for s, part in enumerate(parts):  # nodes listed but weighted by none: the first list
        inverse_move = np.linalg.inv(out.moves[s])
        for k, node in enumerate(part.joints):
            if part.skin is not None and position[node] not in references:
                references[position[node]] = part.ibms[k] @ inverse_move
    return out


def _same(reference: np.ndarray, own: np.ndarray, move: np.ndarray, extent: float) -> bool:
    """Whether IBMs ``reference`` and ``own`` skin the part's moved points alike: the
    file points (|v| <= extent) moved by ``move`` land apart by at most SAME_BIND of
    the part's extent (in the space of ``reference``'s inverse)."""
    difference = np.linalg.solve(reference, own - reference) @ move
    bound = np.linalg.norm(difference[:3, :3], 2) * extent + np.linalg.norm(difference[:3, 3])
    scale = np.linalg.norm(move[:3, :3], 2) * extent + np.linalg.norm(move[:3, 3])
    return bool(bound <= SAME_BIND * max(scale, np.finfo(float).tiny))
