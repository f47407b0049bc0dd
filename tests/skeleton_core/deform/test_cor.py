"""Skinning with optimized centres of rotation against plain references written from Le and
Hodgins 2016: the centres, the deformation, the canonical cylinder, and the centres' cache."""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref
from general_rigs import general_trees, random_case
from hypothesis import given, settings
from hypothesis import strategies as st
from tube_rigs import (
    BEND,
    RADIUS,
    RIGS,
    TWIST,
    cylinder_rig,
    enclosed_volume,
    middle_ring_radii,
)

from skeleton_core import Mesh, Rig, Skeleton, load_rig
from skeleton_core.deform import centres
from skeleton_core.errors import Cancelled
from skeleton_core.model.skin_weights import FIXED_WIDTH

# --- the centres --------------------------------------------------------------------


@pytest.mark.parametrize("most", [FIXED_WIDTH, 7])
@settings(max_examples=10, deadline=None)
@given(tree=general_trees(min_joints=2, max_joints=6))
def test_centres_match_the_reference(most, tree):
    rig, vertices, weights, _ = random_case(tree, most, rigid=True, affine=False, faces=40)
    ours = centres.rotation_centres(rig.rest_points, rig.mesh.faces, rig.skin_weights)
    expected = ref.cor_centres(vertices, rig.mesh.faces, weights)
    np.testing.assert_allclose(ours, expected, rtol=1e-10, atol=1e-10)
    # Vertex 0 has no weight and single-influence vertices no pair: they keep their place.
    single = np.count_nonzero(weights, axis=1) < 2
    np.testing.assert_array_equal(ours[single], vertices[single])
    assert np.any(ours[~single] != vertices[~single])  # the others really moved


def test_a_vertex_no_triangle_resembles_keeps_its_place():
    skeleton = Skeleton([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], [-1, 0, 1])
    vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]]  # the last is in no triangle
    # and weighs joint 2, which no triangle weighs: its similarity to all is zero.
    weights = [[0.5, 0.5, 0], [0.2, 0.8, 0], [0.9, 0.1, 0], [0.5, 0, 0.5]]
    rig = Rig(skeleton, Mesh(vertices, [[0, 1, 2]]), weights)
    ours = centres.rotation_centres(rig.rest_points, rig.mesh.faces, rig.skin_weights)
    np.testing.assert_array_equal(ours[3], [5.0, 5.0, 5.0])
    # One triangle: every other vertex's centre is its centroid.
    np.testing.assert_allclose(ours[:3], np.tile([1 / 3, 1 / 3, 0.0], (3, 1)), atol=1e-7)


def test_a_point_cloud_skins_as_lbs_does():
    # No triangles: every centre is its vertex, and p' = R (p - p) + sum w M_j p.
    rig = RIGS["csr"]
    cloud = Rig(rig.skeleton, Mesh(rig.mesh.vertices, np.zeros((0, 3), int)), rig.weights)
    deformer = cloud.deformer("cor")
    np.testing.assert_array_equal(deformer.centres, cloud.rest_points)
    pose = np.random.default_rng(9).uniform(-1, 1, (cloud.num_joints, 3))
    np.testing.assert_allclose(cloud.skin(pose, method="cor"), cloud.skin(pose), atol=2e-6)


def test_model1_centres_match_the_reference(models_dir):
    rig = load_rig(models_dir / "Model1")
    calls = []
    deformer = rig.deformer("cor", progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1][0] == calls[-1][1]
    assert [done for done, _ in calls] == list(range(1, len(calls) + 1))
    dense = rig.skin_weights.to_csr().toarray()
    data = ref.triangle_data(rig.rest_points, rig.mesh.faces, dense)
    picks = np.random.default_rng(2).choice(np.flatnonzero((dense > 0).sum(axis=1) >= 2), 6)
    for i in picks:
        expected = ref.cor_centre_of_vertex(dense[i], *data)
        np.testing.assert_allclose(deformer.centres[i], expected, rtol=0, atol=2e-6)


# --- the deformation ----------------------------------------------------------------


@pytest.mark.parametrize("most", [FIXED_WIDTH, 7])
@pytest.mark.parametrize(("rigid", "affine"), [(True, False), (False, False), (False, True)])
@settings(max_examples=20, deadline=None)
@given(tree=general_trees(min_joints=2, max_joints=8))
def test_cor_skinning_matches_the_reference(most, rigid, affine, tree):
    rig, vertices, weights, matrices = random_case(tree, most, rigid, affine, faces=30)
    deformer = rig.deformer("cor")
    ours = rig.skin(tree["angles"], method="cor")
    expected = ref.cor_skin(vertices, weights, matrices, deformer.centres.astype(np.float64))
    scale = max(1.0, float(np.abs(expected).max()))
    np.testing.assert_allclose(ours, expected, rtol=0, atol=2e-5 * scale)
    np.testing.assert_array_equal(ours[0], [0.0, 0.0, 0.0])  # no weight: the origin


@pytest.mark.parametrize("most", [FIXED_WIDTH, 7])
@settings(max_examples=10, deadline=None)
@given(tree=general_trees(min_joints=2, max_joints=8), picks=st.integers(0, 2**32 - 1))
def test_only_the_listed_rows_are_written(most, tree, picks):
    rig, vertices, _, _ = random_case(tree, most, rigid=False, affine=False, faces=30)
    deformer = rig.deformer("cor")
    matrices = rig.skinning_matrices(rig.skeleton.world_transforms(tree["angles"]))
    full = np.empty((len(vertices), 3), np.float32)
    deformer.deform(matrices, full)
    rows = np.random.default_rng(picks).choice(len(vertices), 7, replace=False)
    out = np.full((len(vertices), 3), 7.0, np.float32)
    deformer.deform(matrices, out, rows=rows)
    np.testing.assert_array_equal(out[rows], full[rows])
    others = np.setdiff1d(np.arange(len(vertices)), rows)
    assert np.all(out[others] == 7.0)


def test_model1_skin_matches_the_reference(models_dir):
    rig = load_rig(models_dir / "Model1")
    deformer = rig.deformer("cor")
    angles = np.random.default_rng(4).uniform(-1.0, 1.0, size=(rig.num_joints, 3))
    dense = rig.skin_weights.to_csr().toarray()
    picks = np.random.default_rng(6).choice(rig.num_vertices, 300, replace=False)
    matrices = rig.skinning_matrices(rig.skeleton.world_transforms(angles))
    centres64 = deformer.centres[picks].astype(np.float64)
    expected = ref.cor_skin(rig.rest_points[picks], dense[picks], matrices, centres64)
    got = rig.skin(angles, method="cor")[picks]
    np.testing.assert_allclose(got, expected, rtol=0, atol=2e-6)


# --- the canonical cylinder ---------------------------------------------------------


def test_the_middle_ring_turns_about_the_axis():
    deformer = cylinder_rig().deformer("cor")
    ring = deformer.centres[20 * 32 : 21 * 32]  # by symmetry, on the axis at x = 1
    np.testing.assert_allclose(ring, np.tile([1.0, 0.0, 0.0], (32, 1)), atol=1e-6)


def test_twisted_half_a_turn_cor_keeps_the_radius():
    rig = cylinder_rig()
    assert middle_ring_radii(rig.skin(TWIST)).max() < 0.01 * RADIUS  # LBS collapses
    np.testing.assert_allclose(middle_ring_radii(rig.skin(TWIST, method="cor")), RADIUS, rtol=0.05)


def test_bent_a_quarter_turn_cor_keeps_the_volume():
    rig = cylinder_rig()
    rest = enclosed_volume(rig.rest_points, rig.mesh.faces)
    lbs = enclosed_volume(rig.skin(BEND), rig.mesh.faces) / rest
    cor = enclosed_volume(rig.skin(BEND, method="cor"), rig.mesh.faces) / rest
    assert 1.0 - lbs > 0.04
    assert abs(1.0 - cor) < 0.01


# --- the cache ----------------------------------------------------------------------


def small_rig(shift: float = 0.0) -> Rig:
    """The cylinder, its weights' ramp moved by ``shift``."""
    return cylinder_rig(blend=(0.6 + shift, 1.4 + shift))


class Calls:
    def __init__(self) -> None:
        self.progress: list[tuple[int, int]] = []

    def __call__(self, done: int, total: int) -> None:
        self.progress.append((done, total))


def entries(cache_dir) -> list:
    return sorted(p.name for p in cache_dir.iterdir())


def test_a_cache_hit_skips_the_precompute(tmp_path):
    first, again = Calls(), Calls()
    built = small_rig().deformer("cor", progress=first, cache_dir=tmp_path)
    assert first.progress and not built.from_cache
    (name,) = entries(tmp_path)
    assert name.startswith("cor-centres-") and name.endswith(".npy")
    read = small_rig().deformer("cor", progress=again, cache_dir=tmp_path)  # a fresh rig
    assert read.from_cache and again.progress == []
    np.testing.assert_array_equal(read.centres, built.centres)


def test_changed_weights_miss_the_old_entry(tmp_path):
    small_rig().deformer("cor", cache_dir=tmp_path)
    calls = Calls()
    other = small_rig(shift=0.1).deformer("cor", progress=calls, cache_dir=tmp_path)
    assert calls.progress and not other.from_cache
    assert len(entries(tmp_path)) == 2


def spoil(path, kind: str) -> None:
    good = path.read_bytes()
    count = len(np.load(path))
    spoilt = {
        "garbage": b"not a numpy file at all",
        "empty": b"",
        "truncated": good[: len(good) // 2],
        "shape": None,
        "dtype": None,
        "nan": None,
        "pickle": None,
        # One flipped bit in the last centre: still the right shape, type and finite.
        "bitflip": good[:-40] + bytes([good[-40] ^ 1]) + good[-39:],
    }[kind]
    if spoilt is not None:
        path.write_bytes(spoilt)
    elif kind == "shape":
        np.save(path, np.zeros((count - 1, 3)))
    elif kind == "dtype":
        np.save(path, np.zeros((count, 3), np.float32))
    elif kind == "nan":
        bad = np.load(path)
        bad[5, 1] = np.nan
        np.save(path, bad)
    else:
        np.save(path, np.array([{"centres": 1}] * count, dtype=object), allow_pickle=True)


@pytest.mark.parametrize(
    "kind", ["garbage", "empty", "truncated", "shape", "dtype", "nan", "pickle", "bitflip"]
)
def test_a_spoilt_entry_is_rebuilt_and_replaced(tmp_path, kind):
    expected = small_rig().deformer("cor", cache_dir=tmp_path).centres
    (path,) = tmp_path.iterdir()
    spoil(path, kind)
    calls = Calls()
    rebuilt = small_rig().deformer("cor", progress=calls, cache_dir=tmp_path)
    assert calls.progress and not rebuilt.from_cache
    np.testing.assert_array_equal(rebuilt.centres, expected)
    assert small_rig().deformer("cor", cache_dir=tmp_path).from_cache  # replaced, sound


@pytest.mark.parametrize("after", [0, 3])
def test_cancelling_raises_and_writes_nothing(tmp_path, after):
    rig = small_rig()
    checks = []

    def cancelled() -> bool:
        checks.append(1)
        return len(checks) > after

    calls = Calls()
    with pytest.raises(Cancelled):
        rig.deformer("cor", progress=calls, cancelled=cancelled, cache_dir=tmp_path)
    assert len(calls.progress) == after
    assert entries(tmp_path) == []
    deformer = rig.deformer("cor", cache_dir=tmp_path)  # nothing kept: bound afresh
    assert not deformer.from_cache and len(entries(tmp_path)) == 1


def test_an_unwritable_cache_only_costs_the_saving(tmp_path):
    blocked = tmp_path / "a file"
    blocked.write_bytes(b"")
    deformer = small_rig().deformer("cor", cache_dir=blocked / "cache")
    assert not deformer.from_cache and deformer.centres.shape == (small_rig().num_vertices, 3)


def test_methods_without_a_precompute_ignore_the_options(tmp_path):
    calls = Calls()
    rig = small_rig()
    for method in ("lbs", "dqs"):
        rig.deformer(method, progress=calls, cancelled=lambda: True, cache_dir=tmp_path)
        assert rig.skin(BEND, method=method).shape == (rig.num_vertices, 3)
    assert calls.progress == [] and entries(tmp_path) == []
