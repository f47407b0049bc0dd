"""diagnose: each kind of fault, planted in a small strip rig, is found at exactly its
vertices; random rigs agree with plain per-vertex and per-edge references."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.sparse
from handmade_rigs import carrier_rig
from weight_rigs import (
    ANKLE,
    COLUMNS,
    HIP,
    KNEE,
    ROOT,
    ROWS,
    blender_character,
    clean_weights,
    first_copies,
    mesh_edges,
    mixamo_robot,
    neighbour_lists,
    part_groups,
    point_segment_distance,
    reference_distant,
    reference_gradient,
    reference_islands,
    reference_row_kinds,
    reference_torn,
    regions,
    split_at_row,
    strip_rig,
    unity_character,
    vertex,
)

from skeleton_core import Mesh, Rig, Skeleton
from skeleton_core.model.mesh import MeshPart
from skeleton_core.weights import (
    KINDS,
    MeshAdjacency,
    bone_distances,
    bone_segments,
    diagnose,
    mesh_adjacency,
    to_json,
)


def by_kind(findings, kind):
    return [f for f in findings if f.kind == kind]


def only(findings, kind):
    (finding,) = by_kind(findings, kind)
    return finding


def test_clean_weights_give_no_finding():
    assert diagnose(strip_rig()) == []


def test_an_unnormalised_row_is_a_row_sum_error_naming_it():
    weights = clean_weights()
    weights[vertex(2, 1)] *= 1.1
    weights[vertex(3, 2)] *= 1 + 5e-4  # within the tolerance
    findings = diagnose(strip_rig(weights))
    assert [f.kind for f in findings] == ["row-sum"]
    finding = findings[0]
    assert finding.severity == "error" and finding.joint is None
    assert finding.vertices.tolist() == [vertex(2, 1)]
    assert finding.vertices.dtype == np.int64
    assert "1 vertex whose weights do not sum to 1" in finding.message
    assert "sums from 1.1 to 1.1" in finding.message


def test_an_unweighted_vertex_is_an_error_and_its_edges_are_abrupt():
    weights = clean_weights()
    lone = vertex(1, 0)
    weights[lone] = 0
    findings = diagnose(strip_rig(weights))
    assert [f.kind for f in findings] == ["unweighted", "abrupt-gradient"]
    unweighted = only(findings, "unweighted")
    assert unweighted.severity == "error" and unweighted.vertices.tolist() == [lone]
    # Its hip weight drops from 1 to 0 towards every neighbour: (0,0), (1,1), (2,0), (2,1).
    abrupt = only(findings, "abrupt-gradient")
    assert abrupt.joint == HIP and abrupt.severity == "info"
    neighbours = [vertex(0, 0), vertex(1, 1), vertex(2, 0), vertex(2, 1)]
    assert abrupt.vertices.tolist() == sorted([lone, *neighbours])
    assert "across 4 edges (up to 1)" in abrupt.message


def test_too_many_influences_names_the_vertices_over_the_limit():
    weights = clean_weights()
    crowded = vertex(5, 3)  # hip 0.5, knee 0.5 -> three joints
    weights[crowded, 1:] = [0.4, 0.4, 0.2]
    rig = strip_rig(weights)
    assert by_kind(diagnose(rig), "too-many-influences") == []  # 3 <= 4
    finding = only(diagnose(rig, max_influences=2), "too-many-influences")
    assert finding.vertices.tolist() == [crowded]
    assert finding.message == "1 vertex with more than 2 influences (up to 3)"
    two = only(diagnose(rig, max_influences=1), "too-many-influences")
    expected = [v for v in range(len(weights)) if np.count_nonzero(weights[v]) > 1]
    assert two.vertices.tolist() == expected


def test_negligible_weights_name_every_vertex_holding_one():
    weights = clean_weights()
    weights[vertex(0, 0), 1:] = [1 - 5e-4, 5e-4, 0]
    weights[vertex(7, 2), 1:] = [1e-3, 1 - 1e-3, 0]  # exactly epsilon is not below it
    weights[vertex(9, 1), 1:] = [2e-4, 0.75 - 4e-4, 0.25 + 2e-4]
    findings = diagnose(strip_rig(weights))
    finding = only(findings, "negligible-weights")
    assert finding.vertices.tolist() == [vertex(0, 0), vertex(9, 1)]
    assert finding.message.startswith("2 vertices carry 2 weights below 0.001")


def test_root_weight_names_its_vertices_and_the_root():
    weights = clean_weights()
    weights[vertex(0, 2), :2] = [0.1, 0.9]
    finding = only(diagnose(strip_rig(weights)), "root-weight")
    assert finding.joint == ROOT and finding.severity == "info"
    assert finding.vertices.tolist() == [vertex(0, 2)]
    assert "joint root has weight on 1 vertex (up to 0.1)" in finding.message
    assert ".attach has no root column" in finding.message


def test_a_joints_islands_are_one_finding_and_alike_ones_are_not_repeated():
    weights = clean_weights()
    strays = [vertex(0, 0), vertex(0, 3), vertex(2, 0), vertex(2, 3)]  # not neighbours
    for v in strays:
        weights[v, 1:] = [0.7, 0.3, 0.0]  # knee weight far below its own region
    findings = diagnose(strip_rig(weights))
    assert [f.kind for f in findings] == ["islands"]
    (finding,) = findings
    assert finding.joint == KNEE and finding.severity == "warning"
    assert finding.vertices.tolist() == strays
    assert finding.message == (
        "joint knee: 4 islands of 1 vertex (4 in all), weighted up to 0.3, cut off from "
        "its main region within their mesh part"
    )


def test_the_main_region_is_the_one_with_most_weight_not_most_vertices():
    weights = clean_weights()
    # The ankle's own region: rows 9-11, 12 vertices. A thin tail of 16 vertices (rows
    # 0-3, weight 0.01 each) holds less weight: it is the island, not the ankle's region.
    tail = [vertex(r, c) for r in range(4) for c in range(COLUMNS)]
    weights[tail, 1:] = [0.99, 0.0, 0.01]
    islands = diagnose(strip_rig(weights), island_weight=0.005)
    assert [(f.kind, f.joint, f.vertices.tolist()) for f in islands] == [("islands", ANKLE, tail)]
    # A stray too faint to pull the surface (0.01 < island_weight) is no island.
    assert by_kind(diagnose(strip_rig(weights)), "islands") == []


def two_strips(weights_a: np.ndarray, weights_b: np.ndarray) -> Rig:
    """Two strip rigs' meshes side by side (the second moved 10 along x) as two
    separate pieces of one mesh part, with the given (48, 4) weights each."""
    rig = strip_rig()
    vertices = np.concatenate([rig.mesh.vertices, rig.mesh.vertices + np.array([10.0, 0, 0])])
    faces = np.concatenate([rig.mesh.faces, rig.mesh.faces + rig.num_vertices])
    return Rig(rig.skeleton, Mesh(vertices, faces), np.concatenate([weights_a, weights_b]))


def test_each_separate_piece_is_judged_alone():
    # The second piece is a cap weighted wholly to the knee: a region of its own, in a
    # piece of its own. Before, it was an island of the knee.
    cap = np.zeros((ROWS * COLUMNS, 4))
    cap[:, KNEE] = 1.0
    rig = two_strips(clean_weights(), cap)
    assert diagnose(rig) == []
    # Within that piece, a knee patch cut off from the rest is an island, found there.
    patch = clean_weights()
    stray = [vertex(1, 1), vertex(1, 2)]
    patch[stray, 1:] = [0.6, 0.4, 0.0]
    rig = two_strips(clean_weights(), patch)
    (finding,) = diagnose(rig)
    assert finding.kind == "islands" and finding.joint == KNEE
    assert finding.vertices.tolist() == [v + ROWS * COLUMNS for v in stray]
    weights = np.asarray(rig.weights)
    assert reference_islands(weights, rig.mesh.faces) == {KNEE: finding.vertices.tolist()}


def test_a_stray_vertex_far_from_its_joint_is_a_distant_influence_and_an_island():
    weights = clean_weights()
    stray = vertex(0, 0)  # at (0, 0): the ankle's one bone runs from y = 6 to y = 11
    weights[stray, 1:] = [0.8, 0.0, 0.2]
    findings = diagnose(strip_rig(weights))
    assert [f.kind for f in findings] == ["islands", "distant-influence"]
    distant = only(findings, "distant-influence")
    assert distant.joint == ANKLE and distant.vertices.tolist() == [stray]
    # The ankle's 12 true vertices lie 0.5 or 1.5 from its bone; the median of 13 is 1.5.
    far = np.hypot(1.5, 6.0)  # and the hip's bone passes 1.5 from it
    assert distant.message == (
        f"joint ankle: 1 vertex more than 3 × as far from its bones as its median vertex "
        f"(1.5) and as from the nearest bone, weighted up to 0.2; the farthest at {far:.2g}"
    )
    assert only(findings, "islands").vertices.tolist() == [stray]


def test_an_abrupt_edge_names_both_ends_for_each_joint():
    weights = clean_weights()
    step = vertex(5, 0)  # hip 0.5 -> 1: its upper neighbours hold 0.25
    weights[step, 1:] = [1.0, 0.0, 0.0]
    findings = diagnose(strip_rig(weights))
    assert [(f.kind, f.joint) for f in findings] == [
        ("abrupt-gradient", HIP),
        ("abrupt-gradient", KNEE),
    ]
    # (5,0)-(6,0) and (5,0)-(6,1) jump by 0.75; (5,0)-(5,1) by exactly 0.5, not more.
    for finding in findings:
        assert finding.vertices.tolist() == [step, vertex(6, 0), vertex(6, 1)]
        assert "across 2 edges (up to 0.75), at 3 vertices" in finding.message


def test_non_finite_weights_passed_directly_are_row_sum_errors():
    rig = strip_rig()
    weights = clean_weights()
    weights[vertex(3, 3), 1] = np.nan
    weights[vertex(4, 0), 2] = -0.25
    finding = only(diagnose(rig, weights=weights), "row-sum")
    assert finding.vertices.tolist() == [vertex(3, 3), vertex(4, 0)]
    assert "not finite or are negative" in finding.message


def test_findings_come_in_kind_order_and_serialise(tmp_path):
    weights = clean_weights()
    weights[vertex(0, 2), :2] = [0.1, 0.9]
    weights[vertex(2, 1)] *= 2
    weights[vertex(1, 0)] = 0
    findings = diagnose(strip_rig(weights))
    kinds = [f.kind for f in findings]
    assert kinds == sorted(kinds, key=KINDS.index)
    document = json.loads(json.dumps(to_json("Strip", findings)))
    assert document["rig"] == "Strip"
    severities = [f.severity for f in findings]
    assert document["summary"] == {s: severities.count(s) for s in ("error", "warning", "info")}
    assert [set(f) for f in document["findings"]] == [
        {"kind", "severity", "joint", "vertices", "message"}
    ] * len(findings)
    named = to_json("Strip", findings, strip_rig().skeleton)["findings"]
    assert [f["joint_name"] for f in named] == [
        None if f.joint is None else ["root", "hip", "knee", "ankle"][f.joint] for f in findings
    ]
    assert document["findings"][0] == {
        "kind": "row-sum",
        "severity": "error",
        "joint": None,
        "vertices": [vertex(2, 1)],
        "message": findings[0].message,
    }
    assert [f["kind"] for f in document["findings"]] == kinds


def test_messages_use_thousands_separators():
    count = 1_500
    vertices = np.column_stack([np.arange(count), np.zeros(count), np.zeros(count)])
    skeleton = Skeleton([[0, 0, 0], [1, 0, 0]], [-1, 0])
    weights = np.zeros((count, 2))
    rig = Rig(skeleton, Mesh(vertices, np.zeros((0, 3))), weights)
    assert only(diagnose(rig), "unweighted").message.startswith("1,500 vertices with no weight")


def test_a_mesh_split_at_a_seam_is_still_one_surface():
    rig = strip_rig()
    mesh, source = split_at_row(rig, 5)
    weights = clean_weights()[source]
    assert diagnose(Rig(rig.skeleton, mesh, weights)) == []  # the copies join the rest
    copy = rig.num_vertices  # of vertex (5, 0), which has hip 0.5, knee 0.5
    weights[copy, 1:] = [0.0, 0.0, 1.0]  # the seam tears: the copy follows the ankle
    torn = Rig(rig.skeleton, mesh, weights)
    findings = diagnose(torn)
    seam = only(findings, "torn-seam")
    assert seam.severity == "warning" and seam.vertices.tolist() == [vertex(5, 0), copy]
    assert seam.vertices.tolist() == reference_torn(weights, mesh.vertices)
    assert only(findings, "islands").vertices.tolist() == [copy]
    ankle = next(f for f in by_kind(findings, "abrupt-gradient") if f.joint == ANKLE)
    assert vertex(5, 0) in ankle.vertices and copy in ankle.vertices
    gradient = reference_gradient(weights, mesh.faces, positions=mesh.vertices)
    assert [(f.joint, f.vertices.tolist()) for f in by_kind(findings, "abrupt-gradient")] == [
        (joint, gradient[joint]) for joint in sorted(gradient)
    ]


@pytest.mark.parametrize("seed", range(6))
def test_split_meshes_agree_with_the_references(seed):
    rig = strip_rig()
    mesh, _ = split_at_row(rig, 2 + seed)
    rng = np.random.default_rng(seed)
    weights = rng.random((mesh.num_vertices, 4))
    weights[rng.random(weights.shape) < 0.5] = 0
    split = Rig(rig.skeleton, mesh, weights)
    findings = diagnose(split, gradient_threshold=0.4)
    islands = reference_islands(weights, mesh.faces, positions=mesh.vertices)
    assert [(f.joint, f.vertices.tolist()) for f in by_kind(findings, "islands")] == sorted(
        islands.items()
    )
    torn = reference_torn(weights, mesh.vertices)
    assert [f.vertices.tolist() for f in by_kind(findings, "torn-seam")] == [torn] * bool(torn)
    gradient = reference_gradient(weights, mesh.faces, 0.4, positions=mesh.vertices)
    assert [(f.joint, f.vertices.tolist()) for f in by_kind(findings, "abrupt-gradient")] == [
        (joint, gradient[joint]) for joint in sorted(gradient)
    ]


# --- parts ------------------------------------------------------------------------


def test_adjacency_holds_each_edge_once_and_no_self_edge():
    faces = np.array([[0, 1, 2], [2, 1, 3], [3, 3, 4], [0, 2, 1]])
    adjacency = MeshAdjacency(faces, 6)
    assert adjacency.edges.tolist() == [[0, 1], [0, 2], [1, 2], [1, 3], [2, 3], [3, 4]]
    assert adjacency.degree.tolist() == [2, 3, 3, 3, 1, 0]
    source, neighbour = adjacency.neighbours_of(np.array([3, 5, 0]))
    assert source.tolist() == [3, 3, 3, 0, 0]
    assert neighbour.tolist() == [1, 2, 4, 1, 2]
    dense = adjacency.matrix.toarray()
    assert np.array_equal(dense, dense.T) and dense.sum() == 2 * adjacency.num_edges


def test_adjacency_joins_coincident_vertices_to_the_lowest_of_them():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0.0, -0.0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0]])
    adjacency = MeshAdjacency(np.array([[0, 1, 5]]), 6, positions)
    assert adjacency.edges.tolist() == [[0, 1], [0, 2], [0, 5], [1, 3], [1, 4], [1, 5]]
    assert MeshAdjacency(np.array([[0, 1, 5]]), 6).edges.tolist() == [[0, 1], [0, 5], [1, 5]]


def test_copies_join_within_one_primitive_only_and_parts_follow_the_edges():
    # Two primitives, each a triangle; vertex 3 of the second sits on vertex 0 of the
    # first, vertex 5 on vertex 4 (the second's own seam copy).
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0], [2, 0, 0], [2, 0, 0]])
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    groups = np.array([0, 0, 0, 1, 1, 1])
    apart = MeshAdjacency(faces, 6, positions, groups)
    assert apart.edges.tolist() == [[0, 1], [0, 2], [1, 2], [3, 4], [3, 5], [4, 5]]
    assert [c.tolist() for c in apart.coincident] == [[4], [5]]
    assert apart.parts.tolist() == [0, 0, 0, 1, 1, 1]
    joined = MeshAdjacency(faces, 6, positions)
    assert [c.tolist() for c in joined.coincident] == [[0, 4], [3, 5]]
    assert joined.parts.tolist() == [0] * 6
    expected = mesh_edges(faces, positions, groups)
    assert {tuple(e) for e in apart.edges.tolist()} == expected
    # A Mesh's parts are its primitives: mesh_adjacency keeps them apart.
    parts = [MeshPart("a", 0, 3, 0, 1), MeshPart("b", 3, 6, 1, 2)]
    mesh = Mesh(positions, faces, parts)
    assert mesh_adjacency(mesh).edges.tolist() == apart.edges.tolist()


def test_bone_distances_match_a_plain_point_to_segment_distance():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(50, 3))
    starts = rng.normal(size=(3, 3))
    ends = starts + rng.normal(size=(3, 3))
    ends[2] = starts[2]  # a point
    expected = [
        min(point_segment_distance(p, a, b) for a, b in zip(starts, ends, strict=True))
        for p in points.tolist()
    ]
    # The expanded |o - t d|^2 costs digits near the bone: 1e-9 of the bones' size here.
    np.testing.assert_allclose(bone_distances(points, starts, ends), expected, atol=1e-9)


def test_bones_skip_nodes_that_are_not_joints_and_leaves_run_on():
    rig = carrier_rig()  # Z_UP > Armature > hip > knee; only hip and knee are joints
    positions = np.array([[0, 0, 0], [0, 0, 0], [0, 0, 0.2], [0, 0, 1.2]], dtype=float)
    segments = bone_segments(rig.skeleton, positions)
    hip, knee = positions[2], positions[3]
    np.testing.assert_array_equal(segments[2], [[hip, knee]])  # not from the Armature
    np.testing.assert_allclose(segments[3], [[hip, knee], [knee, [0, 0, 2.2]]], atol=1e-15)
    np.testing.assert_array_equal(segments[0], [[positions[0], positions[0]]])  # a point


# --- random rigs against the references -----------------------------------------------


def random_rig(seed: int) -> tuple[Rig, np.ndarray]:
    """A random grid mesh with a chain skeleton and sparse random weights, some rows
    unnormalised, some empty, some with tiny weights."""
    rng = np.random.default_rng(seed)
    rows, columns = rng.integers(3, 9), rng.integers(3, 7)
    vertices = np.array([(c, r, 0.0) for r in range(rows) for c in range(columns)], float)
    vertices += rng.normal(scale=0.1, size=vertices.shape)
    faces = []
    for r in range(rows - 1):
        for c in range(columns - 1):
            a, b, d, e = (
                r * columns + c,
                r * columns + c + 1,
                (r + 1) * columns + c,
                (r + 1) * columns + c + 1,
            )
            faces += [(a, b, e), (a, e, d)]
    faces = np.array(faces)[rng.random(len(faces)) < 0.85]  # holes split regions
    num_joints = int(rng.integers(2, 7))
    offsets = rng.normal(size=(num_joints, 3))
    parents = [-1, *(int(rng.integers(0, j)) for j in range(1, num_joints))]
    weights = rng.random((len(vertices), num_joints))
    weights[rng.random(weights.shape) < 0.55] = 0
    weights[rng.random(weights.shape) < 0.1] *= 1e-3
    weights[rng.random(len(weights)) < 0.05] = 0
    sums = weights.sum(axis=1, keepdims=True)
    normal = rng.random(len(weights)) < 0.8
    weights[normal] /= np.where(sums[normal] > 0, sums[normal], 1)
    rig = Rig(Skeleton(offsets, parents), Mesh(vertices, faces), weights)
    return rig, weights


@pytest.mark.parametrize("seed", range(12))
def test_random_rigs_agree_with_the_references(seed):
    rig, weights = random_rig(seed)
    given = weights if seed % 2 else scipy.sparse.csr_array(weights)
    findings = diagnose(rig, weights=given, max_influences=2, gradient_threshold=0.3)
    rows = reference_row_kinds(weights, max_influences=2)
    for kind, key in (
        ("row-sum", "row-sum"),
        ("unweighted", "unweighted"),
        ("too-many-influences", "too-many-influences"),
        ("negligible-weights", "negligible"),
    ):
        found = by_kind(findings, kind)
        assert [f.vertices.tolist() for f in found] == ([rows[key]] if rows[key] else [])
    root = rig.skeleton.root
    expected_root = [i for i in range(len(weights)) if weights[i, root] > 0]
    assert [f.vertices.tolist() for f in by_kind(findings, "root-weight")] == (
        [expected_root] if expected_root else []
    )
    islands = reference_islands(weights, rig.mesh.faces)
    assert [(f.joint, f.vertices.tolist()) for f in by_kind(findings, "islands")] == sorted(
        islands.items()
    )
    distant = reference_distant(rig, weights)
    assert [(f.joint, f.vertices.tolist()) for f in by_kind(findings, "distant-influence")] == [
        (joint, distant[joint]) for joint in sorted(distant)
    ]
    gradient = reference_gradient(weights, rig.mesh.faces, threshold=0.3)
    assert [(f.joint, f.vertices.tolist()) for f in by_kind(findings, "abrupt-gradient")] == [
        (joint, gradient[joint]) for joint in sorted(gradient)
    ]


def test_model1_diagnosis_agrees_with_the_references(models_dir):
    from skeleton_core import load_rig

    rig = load_rig(models_dir / "Model1")
    weights = np.asarray(rig.weights)
    findings = diagnose(rig)
    rows = reference_row_kinds(weights)
    assert only(findings, "too-many-influences").vertices.tolist() == rows["too-many-influences"]
    assert only(findings, "negligible-weights").vertices.tolist() == rows["negligible"]
    assert by_kind(findings, "row-sum") == [] and rows["row-sum"] == []
    gradient = reference_gradient(weights, rig.mesh.faces)
    assert [(f.joint, f.vertices.tolist()) for f in by_kind(findings, "abrupt-gradient")] == [
        (joint, gradient[joint]) for joint in sorted(gradient)
    ]


def test_grid_shape_constants_match_the_rig():
    rig = strip_rig()
    assert rig.num_vertices == ROWS * COLUMNS


# --- rigs as exporters write them, and real files -------------------------------------


def warnings_and_errors(findings):
    return [f for f in findings if f.severity != "info"]


@pytest.mark.parametrize("make", [blender_character, mixamo_robot, unity_character])
def test_sound_exported_rigs_carry_no_error_or_warning(make):
    rig = make()
    findings = diagnose(rig)
    assert warnings_and_errors(findings) == []
    weights = np.asarray(rig.weights)
    groups = part_groups(rig.mesh)
    # The references agree that the weights are sound: separate pieces judged alone.
    assert (
        reference_islands(weights, rig.mesh.faces, positions=rig.mesh.vertices, groups=groups) == {}
    )
    assert reference_torn(weights, rig.mesh.vertices, groups) == []


def test_the_mixamo_robot_spreads_each_joint_over_separate_pieces():
    # What made the old whole-mesh count report dozens of islands and nothing else: each
    # joint's weight covers its tube, its cap and the next tube, separate pieces.
    rig = mixamo_robot()
    weights = np.asarray(rig.weights)
    neighbours = neighbour_lists(rig.mesh.faces, rig.num_vertices, rig.mesh.vertices)
    assert len(regions(set(range(rig.num_vertices)), neighbours)) >= 18  # pieces
    spread = 0
    for joint in range(rig.num_joints):
        inside = {i for i in range(rig.num_vertices) if weights[i, joint] > 1e-3}
        spread += max(len(regions(inside, neighbours)) - 1, 0)
    assert spread > 20
    assert by_kind(diagnose(rig), "islands") == []


def test_a_rigid_part_on_a_node_that_is_not_a_joint_is_sound():
    rig = blender_character()
    hat = rig.skeleton.names.index("Hat")
    assert not rig.skeleton.is_joint[hat]
    part = next(p for p in rig.mesh.parts if p.name == "Hat")
    hat_vertices = range(part.vertex_start, part.vertex_stop)
    weights = np.asarray(rig.weights)
    assert np.all(weights[hat_vertices, hat] == 1.0)
    involved = {v for f in diagnose(rig) for v in f.vertices.tolist()}
    assert involved.isdisjoint(hat_vertices)
    # A static mesh weighted to a root that is not a joint: no root weight either.
    armature = rig.skeleton.root
    static = weights.copy()
    static[hat_vertices] = 0.0
    static[hat_vertices, armature] = 1.0
    assert by_kind(diagnose(rig, weights=static), "root-weight") == []


def test_faults_planted_in_an_exported_rig_are_found_where_planted():
    rig = blender_character()
    weights = np.asarray(rig.weights).copy()
    names = rig.skeleton.names
    head, hips = names.index("Head"), names.index("Hips")
    body = rig.mesh.parts[0]
    # A torn seam: one UV-seam copy low on the body follows the head.
    copy = 2 * 13 - 1  # ring 1's seam copy (13 vertices a ring, the last a copy)
    assert copy in first_copies(rig.mesh.vertices, part_groups(rig.mesh))
    weights[copy] = 0.0
    weights[copy, head] = 1.0
    # A patch of head weight on the hips' ring, cut off from the head's own: an island.
    low = np.flatnonzero(rig.mesh.vertices[: body.vertex_stop, 1] < 0.96)[:5]
    weights[low] = 0.0
    weights[low, [hips]] = 0.6
    weights[low, [head]] = 0.4
    # Head weight on the foot: far from the head's bones, right by the foot's. On a
    # separate piece (the leg) it is the head's only region there, so no island.
    leg = rig.mesh.parts[1]
    foot = leg.vertex_start + np.flatnonzero(
        rig.mesh.vertices[leg.vertex_start : leg.vertex_stop, 1] < 0.15
    )
    weights[foot] *= 0.7
    weights[foot, head] = 0.3
    findings = diagnose(rig, weights=weights)
    assert {f.kind for f in warnings_and_errors(findings)} == {
        "torn-seam",
        "islands",
        "distant-influence",
    }
    groups = part_groups(rig.mesh)
    assert only(findings, "torn-seam").vertices.tolist() == reference_torn(
        weights, rig.mesh.vertices, groups
    )
    assert copy in only(findings, "torn-seam").vertices
    islands = reference_islands(weights, rig.mesh.faces, positions=rig.mesh.vertices, groups=groups)
    assert [(f.joint, f.vertices.tolist()) for f in by_kind(findings, "islands")] == sorted(
        islands.items()
    )
    assert set(low) | {copy} <= set(islands[head])
    assert set(islands[head]).isdisjoint(foot)
    distant = reference_distant(rig, weights)
    assert [(f.joint, f.vertices.tolist()) for f in by_kind(findings, "distant-influence")] == [
        (joint, distant[joint]) for joint in sorted(distant)
    ]
    assert set(foot) <= set(distant[head])


def test_a_rig_of_rigid_parts_only_has_no_bone_to_be_distant_from():
    # A glTF file with no skin opens as rigid parts on nodes: no joint, so no bone.
    skeleton = Skeleton(np.zeros((1, 3)), [-1], ["pedestal"], is_joint=[False])
    points = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    rig = Rig(skeleton, Mesh(points, np.array([[0, 1, 2]])), np.ones((3, 1)))
    assert diagnose(rig) == []
