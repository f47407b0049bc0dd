"""The weight brush (skeleton_core.weights.paint) against a plain per-vertex reference
written from the issue's formulas (#23): modes, falloffs, several dabs, normalisation
with locks and the nearest bone, mirror, posed points, untouched rows bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse
from real_rigs import cached_rig

from skeleton_core import Mesh, Rig, Skeleton
from skeleton_core.weights import (
    FALLOFFS,
    MODES,
    bind_positions,
    bone_segments,
    mesh_adjacency,
    mirrored_joints,
    paint_stroke,
)

# --- the reference ----------------------------------------------------------------


def reference_falloff(t: float, falloff: str) -> float:
    if t >= 1:
        return 0.0
    return {"smooth": 1 - 3 * t * t + 2 * t**3, "linear": 1 - t, "constant": 1.0}[falloff]


def segment_distance(p, a, b) -> float:
    d = b - a
    length2 = float(d @ d)
    t = 0.0 if length2 == 0 else min(max(float((p - a) @ d) / length2, 0.0), 1.0)
    return float(np.linalg.norm(p - (a + t * d)))


def nearest_bones(rig: Rig, vertex: int, joint: int, locked: set[int]) -> set[int]:
    """The unlocked true joints other than ``joint`` whose bones are nearest the vertex
    at rest (several where bones meet, within 1e-9: a tie either may win); empty if
    there is none."""
    segments = bone_segments(rig.skeleton, bind_positions(rig))
    distances = {}
    for k in range(rig.num_joints):
        if k == joint or k in locked or not rig.skeleton.is_joint[k]:
            continue
        p = rig.mesh.vertices[vertex]
        distances[k] = min(segment_distance(p, a, b) for a, b in segments[k])
    if not distances:
        return set()
    nearest = min(distances.values())
    return {k for k, distance in distances.items() if distance <= nearest + 1e-9}


def reference_pass(rig, weights, joint, dabs, radius, strength, mode, falloff, locked, points):
    """One joint's stroke, vertex by vertex: the (N, J) dense weights after it."""
    before = np.array(weights, dtype=np.float64)
    after = before.copy()
    if joint in locked:
        return after
    neighbours = None
    if mode == "smooth":
        adjacency = mesh_adjacency(rig.mesh)
        neighbours = [
            adjacency.neighbours[adjacency.indptr[i] : adjacency.indptr[i + 1]]
            for i in range(len(before))
        ]
    for i in range(len(before)):
        d = min(float(np.linalg.norm(points[i] - c)) for c in dabs)
        f = reference_falloff(d / radius, falloff)
        if f == 0:
            continue
        w = before[i, joint]
        if mode == "add":
            new = min(w + strength * f, 1.0)
        elif mode == "subtract":
            new = max(w - strength * f, 0.0)
        elif mode == "replace":
            new = w + f * (strength - w)
        elif len(neighbours[i]):
            mean = sum(before[n, joint] for n in neighbours[i]) / len(neighbours[i])
            new = w + strength * f * (mean - w)
        else:
            new = w
        if new == w:
            continue
        lock_sum = sum(before[i, k] for k in locked if k != joint)
        others = [k for k in range(before.shape[1]) if k != joint and k not in locked]
        cap = max(1.0 - lock_sum, 0.0)  # what keeps the sum at 1 limits the change:
        new = max(min(new, cap), w) if new > w else min(new, cap)  # a rise stays one
        rest = max(1.0 - lock_sum - new, 0.0)
        other_sum = sum(before[i, k] for k in others)
        if other_sum > 0:
            for k in others:
                after[i, k] = before[i, k] * rest / other_sum
        elif rest > 0:
            heirs = nearest_bones(rig, i, joint, locked) if rig is not None else set()
            heir = min(heirs, default=-1)
            if heir >= 0:
                after[i, heir] = rest
            else:
                new += rest
        after[i, joint] = new
    return after


def reference_stroke(
    rig,
    joint,
    dabs,
    *,
    radius,
    strength,
    mode,
    falloff="smooth",
    locked=(),
    mirror=None,
    points=None,
    weights=None,
):
    weights = rig.weights if weights is None else weights
    weights = weights.toarray() if scipy.sparse.issparse(weights) else np.asarray(weights)
    points = rig.mesh.vertices if points is None else np.asarray(points, dtype=np.float64)
    dabs = np.asarray(dabs, dtype=np.float64).reshape(-1, 3)
    passes = [(joint, dabs)]
    if mirror == "x":
        x = rig.mesh.vertices[:, 0]
        plane = (x.min() + x.max()) / 2
        reflected = dabs.copy()
        reflected[:, 0] = 2 * plane - dabs[:, 0]
        other = int(mirrored_joints(rig)[joint])
        passes = (
            [(joint, np.vstack([dabs, reflected]))]
            if other == joint
            else [(joint, dabs), (other, reflected)]
        )
    for painted, centres in passes:
        weights = reference_pass(
            rig, weights, painted, centres, radius, strength, mode, falloff, set(locked), points
        )
    return weights


# --- small rigs -----------------------------------------------------------------------

NAMES = ("root", "spine", "l_arm", "r_arm", "l_hand", "r_hand")


def grid_rig(names=NAMES, seed: int = 0, zeros: float = 0.4) -> Rig:
    """A 15 x 15 grid over x in [-1, 1], y in [0, 2] (z a gentle bump), triangulated; a
    root, a spine and two symmetric arms; random normalised weights, some dropped."""
    n = 15
    x, y = np.meshgrid(np.linspace(-1, 1, n), np.linspace(0, 2, n))
    vertices = np.column_stack([x.ravel(), y.ravel(), 0.1 * np.cos(x.ravel() * y.ravel())])
    k = np.arange(n - 1)
    a = (k[:, None] * n + k[None, :]).ravel()
    faces = np.concatenate([np.stack([a, a + 1, a + n + 1], 1), np.stack([a, a + n + 1, a + n], 1)])
    offsets = [[0, 0, 0], [0, 1, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0], [0.4, 0, 0], [-0.4, 0, 0]]
    skeleton = Skeleton(np.array(offsets, float), [-1, 0, 1, 1, 2, 3], names)
    rng = np.random.default_rng(seed)
    weights = rng.uniform(0, 1, (n * n, len(offsets)))
    weights[rng.uniform(size=weights.shape) < zeros] = 0
    weights[weights.sum(axis=1) == 0, 1] = 1.0
    weights /= weights.sum(axis=1, keepdims=True)
    return Rig(skeleton, Mesh(vertices, faces), scipy.sparse.csr_array(weights))


def assert_matches(result, expected: np.ndarray, before: np.ndarray) -> None:
    """The stroke's weights equal the reference's; rows the reference leaves are
    untouched bit for bit and are not reported changed; changed rows sum to 1."""
    after = result.weights.toarray()
    np.testing.assert_allclose(after, expected, rtol=0, atol=1e-12)
    same = np.all(expected == before, axis=1)
    assert np.array_equal(after[same], before[same])  # bit for bit
    assert not np.isin(np.flatnonzero(same), result.changed).any()
    moved = np.flatnonzero(~np.all(np.abs(expected - before) <= 1e-12, axis=1))
    assert np.isin(moved, result.changed).all()
    np.testing.assert_allclose(after[result.changed].sum(axis=1), 1.0, atol=1e-12)
    assert result.weights.has_canonical_format and not np.any(result.weights.data == 0)


DABS = np.array([[0.3, 1.2, 0.1], [0.45, 1.35, 0.1], [0.6, 1.45, 0.1]])


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("falloff", FALLOFFS)
def test_each_mode_and_falloff_matches_the_reference(mode: str, falloff: str) -> None:
    rig = grid_rig()
    before = rig.weights.toarray()
    kwargs = dict(radius=0.35, strength=0.6, mode=mode, falloff=falloff)
    result = paint_stroke(rig, 2, DABS, **kwargs)
    expected = reference_stroke(rig, 2, DABS, **kwargs)
    assert len(result.changed) > 0
    assert_matches(result, expected, before)
    assert result.report.startswith(f"Paint {mode} joint l_arm: ")


def test_falloff_values_follow_their_formulas() -> None:
    from skeleton_core.weights import falloff_curve

    t = np.array([0.0, 0.25, 0.5, 0.999, 1.0, 2.0])
    np.testing.assert_allclose(
        falloff_curve(t, "smooth"), [1, 0.84375, 0.5, 1 - 3 * 0.999**2 + 2 * 0.999**3, 0, 0]
    )
    np.testing.assert_allclose(falloff_curve(t, "linear"), [1, 0.75, 0.5, 0.001, 0, 0], atol=1e-15)
    np.testing.assert_array_equal(falloff_curve(t, "constant"), [1, 1, 1, 1, 0, 0])


def test_several_dabs_take_the_largest_falloff_once() -> None:
    """Two overlapping constant dabs add s once where they overlap, not twice."""
    rig = grid_rig(zeros=0.0)
    before = rig.weights.toarray()
    dabs = np.array([[0.0, 1.0, 0.1], [0.1, 1.0, 0.1]])
    result = paint_stroke(rig, 1, dabs, radius=0.3, strength=0.2, mode="add", falloff="constant")
    after = result.weights.toarray()
    both = np.flatnonzero(
        np.all(np.linalg.norm(rig.mesh.vertices[:, None] - dabs, axis=2) < 0.3, 1)
    )
    assert len(both) > 2
    np.testing.assert_allclose(after[both, 1], np.minimum(before[both, 1] + 0.2, 1.0))


def test_rows_outside_every_dab_are_untouched_bit_for_bit() -> None:
    rig = grid_rig()
    before = rig.weights
    result = paint_stroke(rig, 3, DABS * [-1, 1, 1], radius=0.3, strength=1.0, mode="replace")
    far = np.min(np.linalg.norm(rig.mesh.vertices[:, None] - DABS * [-1, 1, 1], axis=2), 1) >= 0.3
    rows_before, rows_after = before[np.flatnonzero(far)], result.weights[np.flatnonzero(far)]
    assert np.array_equal(rows_before.indptr, rows_after.indptr)
    assert np.array_equal(rows_before.indices, rows_after.indices)
    assert rows_before.data.tobytes() == rows_after.data.tobytes()
    for array in ("data", "indices", "indptr"):  # new arrays
        assert not np.shares_memory(getattr(before, array), getattr(result.weights, array))


@pytest.mark.parametrize("mode", ["add", "subtract", "replace", "smooth"])
def test_locked_joints_never_change(mode: str) -> None:
    rig = grid_rig(seed=3)
    before = rig.weights.toarray()
    kwargs = dict(radius=0.5, strength=0.7, mode=mode, locked=(1, 4))
    result = paint_stroke(rig, 2, DABS, **kwargs)
    assert np.array_equal(result.weights.toarray()[:, [1, 4]], before[:, [1, 4]])
    assert_matches(result, reference_stroke(rig, 2, DABS, **kwargs), before)


def test_a_decrease_with_no_other_weight_goes_to_the_nearest_bone() -> None:
    rig = grid_rig()
    weights = np.zeros((rig.num_vertices, rig.num_joints))
    weights[:, 2] = 1.0  # all on l_arm
    rig = rig.with_weights(weights)
    # The root is locked too: its bone (root -> spine) is the spine's as well, a tie.
    result = paint_stroke(rig, 2, DABS, radius=0.35, strength=0.5, mode="subtract", locked=(0, 3))
    after = result.weights.toarray()
    assert len(result.changed)
    expected = reference_stroke(
        rig, 2, DABS, radius=0.35, strength=0.5, mode="subtract", locked=(0, 3)
    )
    for vertex in result.changed:
        assert after[vertex, 2] == pytest.approx(expected[vertex, 2], abs=1e-12)
        (heir,) = set(np.flatnonzero(after[vertex])) - {2}
        assert heir in nearest_bones(rig, vertex, 2, {0, 3})
        assert after[vertex, heir] == pytest.approx(1.0 - after[vertex, 2], abs=1e-15)
    moved = np.flatnonzero(np.any(expected != weights, axis=1))
    assert np.array_equal(moved, result.changed)


def test_only_locked_joints_left_limits_the_change() -> None:
    """Joint 2 at 0.6 and locked joint 1 at 0.4: nothing can give or take weight."""
    rig = grid_rig()
    weights = np.zeros((rig.num_vertices, rig.num_joints))
    weights[:, 2], weights[:, 1] = 0.6, 0.4
    rig = rig.with_weights(weights)
    locked = (0, 1, 3, 4, 5)
    for mode in ("add", "subtract", "replace"):
        result = paint_stroke(rig, 2, DABS, radius=0.5, strength=0.9, mode=mode, locked=locked)
        assert len(result.changed) == 0 and result.report.endswith("nothing changed")
        assert np.array_equal(result.weights.toarray(), weights)


def test_a_rise_limited_by_locks_never_becomes_a_fall() -> None:
    """Joint 2 at 1e-4 beside locked 0.9999, whose 1 - 0.9999 rounds below 1e-4: an
    add leaves the row as it is. Beside locked 0.8 (a row short of 1), joint 2 rises
    from 0.1 to what makes the sum 1."""
    rig = grid_rig()
    weights = np.zeros((rig.num_vertices, rig.num_joints))
    assert 1.0 - 0.9999 < 1e-4
    weights[:, 2], weights[:, 1] = 1e-4, 0.9999
    weights[::2, 2], weights[::2, 1] = 0.1, 0.8
    rig = rig.with_weights(weights)
    brush = {"radius": 0.5, "strength": 0.9, "mode": "add", "falloff": "constant", "locked": (1,)}
    result = paint_stroke(rig, 2, DABS, **brush)
    after = result.weights.toarray()
    expected = reference_stroke(rig, 2, DABS, **brush)
    np.testing.assert_allclose(after, expected, rtol=0, atol=1e-15)
    rows = np.flatnonzero(np.any(after != weights, axis=1))
    assert len(rows) and np.all(rows % 2 == 0)  # only the rows short of 1
    np.testing.assert_allclose(after[rows, 2], 1.0 - 0.8, atol=1e-15)
    assert np.array_equal(rows, result.changed)


def test_painting_a_locked_joint_changes_nothing() -> None:
    rig = grid_rig()
    result = paint_stroke(rig, 2, DABS, radius=0.5, strength=1, mode="add", locked=[2])
    assert len(result.changed) == 0 and "locked" in result.report
    assert np.array_equal(result.weights.toarray(), rig.weights.toarray())


def test_an_unweighted_row_becomes_whole() -> None:
    """A vertex with no weight, painted: the joint's weight and the rest to the nearest
    other bone, summing to 1."""
    rig = grid_rig()
    weights = rig.weights.toarray()
    inside = np.flatnonzero(np.linalg.norm(rig.mesh.vertices - DABS[0], axis=1) < 0.1)
    weights[inside] = 0
    rig = rig.with_weights(weights)
    result = paint_stroke(rig, 2, DABS[:1], radius=0.35, strength=0.3, mode="add")
    after = result.weights.toarray()
    np.testing.assert_allclose(after[inside].sum(axis=1), 1.0)
    assert_matches(
        result, reference_stroke(rig, 2, DABS[:1], radius=0.35, strength=0.3, mode="add"), weights
    )


# --- mirror ---------------------------------------------------------------------------


def test_joints_pair_by_name_in_any_case() -> None:
    names = (
        "Hips",
        "L_Thigh",
        "r_thigh",
        "LeftArm",
        "RIGHTARM",
        "hand.L",
        "Hand.r",
        "foot_L",
        "Foot_R",
        "Spine",
        "l_lonely",
    )
    n = len(names)
    skeleton = Skeleton(
        np.tile([0.0, 0.1, 0.0], (n, 1)) * (np.arange(n) > 0)[:, None], [-1, *[0] * (n - 1)], names
    )
    rig = Rig(skeleton, Mesh(np.eye(3), [[0, 1, 2]]), np.tile([1.0] + [0] * (n - 1), (3, 1)))
    expected = [0, 2, 1, 4, 3, 6, 5, 8, 7, 9, 10]
    assert mirrored_joints(rig).tolist() == expected


def test_joints_without_names_pair_by_reflected_bind_positions() -> None:
    """Default names: arms at ±0.5 pair; a joint reflected more than 1% of the
    skeleton's size from any other mirrors onto itself."""
    rig = grid_rig(names=None)
    assert mirrored_joints(rig).tolist() == [0, 1, 3, 2, 5, 4]
    offsets = np.array(
        [[0, 0, 0], [0, 1, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0], [0.4, 0, 0], [-0.4, 0.03, 0]]
    )
    skewed = Skeleton(offsets, [-1, 0, 1, 1, 2, 3])
    rig = Rig(skewed, rig.mesh, rig.weights)  # the skeleton spans ~1.6: 1% is 0.016
    assert mirrored_joints(rig).tolist() == [0, 1, 3, 2, 4, 5]


@pytest.mark.parametrize(("joint", "names"), [(2, NAMES), (1, NAMES), (4, None)])
def test_mirror_paints_the_reflection_on_the_mirrored_joint(joint: int, names) -> None:
    rig = grid_rig(names=names, seed=5)
    before = rig.weights.toarray()
    kwargs = dict(radius=0.3, strength=0.5, mode="add", mirror="x", locked=(0,))
    result = paint_stroke(rig, joint, DABS, **kwargs)
    assert_matches(result, reference_stroke(rig, joint, DABS, **kwargs), before)
    mirrored = int(mirrored_joints(rig)[joint])
    left = rig.mesh.vertices[result.changed, 0]
    assert (left > 0).any() and (left < 0).any()  # both sides
    if mirrored != joint:
        assert f"mirrored onto joint {mirrored}" in result.report


# --- posed points, plain weights, arguments ------------------------------------------


def test_posed_points_paint_where_one_sees() -> None:
    """The skin moved rigidly: a dab at a vertex's posed position paints what the dab
    at its rest position paints on the rest skin; the weights are the rest mesh's."""
    rig = grid_rig()
    angle = 0.7
    rotation = np.array(
        [[math.cos(angle), -math.sin(angle), 0], [math.sin(angle), math.cos(angle), 0], [0, 0, 1]]
    )
    posed = rig.mesh.vertices @ rotation.T + [3.0, -1.0, 2.0]
    dabs_posed = DABS @ rotation.T + [3.0, -1.0, 2.0]
    kwargs = dict(radius=0.35, strength=0.4, mode="replace", falloff="linear")
    on_pose = paint_stroke(rig, 2, dabs_posed, points=posed, **kwargs)
    at_rest = paint_stroke(rig, 2, DABS, **kwargs)
    assert np.array_equal(on_pose.changed, at_rest.changed)
    np.testing.assert_allclose(on_pose.weights.toarray(), at_rest.weights.toarray(), atol=1e-12)
    # The window's posed skin is float32: against the reference measuring on it.
    skin = posed.astype(np.float32)
    on_skin = paint_stroke(rig, 2, dabs_posed, points=skin, **kwargs)
    expected = reference_stroke(rig, 2, dabs_posed, points=skin, **kwargs)
    assert_matches(on_skin, expected, rig.weights.toarray())


def test_plain_weights_need_points_and_a_rig_for_smooth_and_mirror() -> None:
    rig = grid_rig()
    kwargs = dict(radius=0.3, strength=0.5)
    with pytest.raises(ValueError, match="points"):
        paint_stroke(rig.weights, 2, DABS, mode="add", **kwargs)
    with pytest.raises(ValueError, match="rig"):
        paint_stroke(rig.weights, 2, DABS, mode="smooth", points=rig.mesh.vertices, **kwargs)
    with pytest.raises(ValueError, match="rig"):
        paint_stroke(
            rig.weights, 2, DABS, mode="add", mirror="x", points=rig.mesh.vertices, **kwargs
        )
    result = paint_stroke(
        rig.weights.toarray(), 2, DABS, mode="add", points=rig.mesh.vertices, **kwargs
    )
    expected = reference_stroke(rig, 2, DABS, mode="add", **kwargs)
    assert_matches(result, expected, rig.weights.toarray())
    assert result.title == "Paint add joint 2"


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"mode": "blur"}, "mode"),
        ({"falloff": "sharp"}, "falloff"),
        ({"radius": 0}, "radius"),
        ({"strength": 1.5}, "strength"),
        ({"mirror": "y"}, "mirror"),
        ({"locked": [9]}, "locked"),
    ],
)
def test_bad_arguments_say_what_is_wrong(change: dict, message: str) -> None:
    kwargs = {"radius": 0.3, "strength": 0.5, "mode": "add", **change}
    with pytest.raises(ValueError, match=message):
        paint_stroke(grid_rig(), 2, DABS, **kwargs)


def test_no_dabs_change_nothing() -> None:
    rig = grid_rig()
    result = paint_stroke(rig, 2, np.zeros((0, 3)), radius=0.3, strength=0.5, mode="add")
    assert len(result.changed) == 0
    assert np.array_equal(result.weights.toarray(), rig.weights.toarray())


# --- Model1 ---------------------------------------------------------------------------


def model1_stroke(rig: Rig, points: np.ndarray) -> np.ndarray:
    """20 dabs down the left arm: from the shoulder (joint 13) to the vertex farthest
    along -x (the hand), across the elbow (joint 14), where the two share weight."""
    shoulder = bind_positions(rig)[13]
    if points is not rig.mesh.vertices:  # posed: the nearest skin point
        shoulder = points[np.argmin(np.linalg.norm(rig.mesh.vertices - shoulder, axis=1))]
    return np.linspace(shoulder, points[np.argmin(rig.mesh.vertices[:, 0])], 20)


@pytest.mark.parametrize("mode", ["add", "smooth"])
def test_a_stroke_on_model1_matches_the_reference(models_dir, mode: str) -> None:
    rig = cached_rig(str(models_dir / "Model1"))
    dabs = model1_stroke(rig, rig.mesh.vertices)
    kwargs = dict(radius=0.04, strength=0.5, mode=mode, locked=(0,))
    joint = 13 if mode == "add" else 14
    result = paint_stroke(rig, joint, dabs, **kwargs)
    before = np.asarray(rig.weights)
    assert 50 < len(result.changed) < rig.num_vertices // 4
    assert_matches(result, reference_stroke(rig, joint, dabs, **kwargs), before)


def test_a_stroke_on_posed_model1_paints_the_posed_skin(models_dir) -> None:
    rig = cached_rig(str(models_dir / "Model1"))
    pose = np.zeros((rig.num_joints, 3))
    pose[13] = [0.0, 0.0, 1.0]  # the left arm swings at the shoulder
    posed = rig.skin(pose)
    dabs = model1_stroke(rig, posed)
    kwargs = dict(radius=0.04, strength=0.8, mode="replace", points=posed)
    result = paint_stroke(rig, 13, dabs, **kwargs)
    assert len(result.changed) > 50
    near = np.min(np.linalg.norm(posed[:, None].astype(np.float64) - dabs, axis=2), axis=1)
    assert np.all(near[result.changed] < 0.04)  # where one sees, not where the rest skin is
    assert_matches(result, reference_stroke(rig, 13, dabs, **kwargs), np.asarray(rig.weights))


# --- painting in the rows it reaches ----------------------------------------------------


def _stored(rig: Rig) -> list[bytes]:
    """The bytes of a rig's CSR weights and of its kernels' arrays."""
    matrix, layout = rig.weights, rig.skin_weights
    arrays = [matrix.indptr, matrix.indices, matrix.data, layout.table_offsets, layout.weights]
    return [np.asarray(a).tobytes() for a in [*arrays, layout.indptr, layout.row_sums]]


def test_a_stroke_and_its_rebinding_write_nothing_they_read():
    rig = grid_rig(seed=7)
    before = _stored(rig)
    result = paint_stroke(rig, 2, DABS[:1], radius=0.3, strength=0.8, mode="add")
    after = rig.with_weights(result.edited, changed_rows=result.changed)
    assert after.edited_weights is result.edited  # not built as one matrix
    assert after.skin_weights.patch is not None  # its changed rows kept apart
    pose = np.zeros((rig.num_joints, 3))
    pose[2] = [0.3, 0.2, 0.9]
    plain = Rig(rig.skeleton, rig.mesh, result.weights.copy())
    assert after.skin(pose).tobytes() == plain.skin(pose).tobytes()
    assert _stored(rig) == before  # weights and kernels' arrays, bit for bit
    assert result.edited.base is rig.weights  # shared, never written


@pytest.mark.parametrize("mode", MODES)
def test_painting_painted_weights_kept_apart_equals_painting_a_plain_copy(mode: str):
    """A second stroke on a rig whose weights are a first stroke's EditedWeights (the
    window's next stroke) against the same strokes on plain CSR copies, bit for bit,
    with locks and mirror."""
    rig = grid_rig(seed=11)
    first = dict(radius=0.35, strength=0.6, mode="add")
    second = dict(radius=0.3, strength=0.5, mode=mode, locked=(1,), mirror="x")
    painted = paint_stroke(rig, 2, DABS, **first)
    edited = rig.with_weights(painted.edited, changed_rows=painted.changed)
    copy = Rig(rig.skeleton, rig.mesh, painted.weights.copy())
    dabs = DABS + np.array([0.1, -0.2, 0.0])
    on_edited = paint_stroke(edited, 4, dabs, **second)
    assert edited.edited_weights is not None  # read without building the matrix
    on_copy = paint_stroke(copy, 4, dabs, **second)
    assert np.array_equal(on_edited.changed, on_copy.changed) and len(on_copy.changed)
    for name in ("indptr", "indices", "data"):
        a, b = getattr(on_edited.weights, name), getattr(on_copy.weights, name)
        assert np.array_equal(a, b) and (name != "data" or a.tobytes() == b.tobytes())
    assert on_edited.report == on_copy.report
    expected = reference_stroke(copy, 4, dabs, **second)
    assert_matches(on_edited, expected, painted.weights.toarray())
