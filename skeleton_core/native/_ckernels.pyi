"""Types of the compiled kernels (``_ckernels.c``). Every array is C-contiguous, of the
dtype ``skeleton_core.native`` converts it to; outputs are written in place. Call them
through ``skeleton_core.native``, which checks dtypes: a wrong one here is a wrong read."""

import numpy as np

def threads() -> int: ...
def forward_kinematics(
    translations: np.ndarray,
    rotations: np.ndarray,
    scales: np.ndarray,
    parents: np.ndarray,
    order: np.ndarray,
    world: np.ndarray,
    euler: np.ndarray = ...,
    /,
) -> None: ...
def skin_csr(
    rest: np.ndarray,
    indptr: np.ndarray,
    table_offsets: np.ndarray,
    weights: np.ndarray,
    table: np.ndarray,
    out: np.ndarray,
    rows: np.ndarray = ...,
    /,
) -> None: ...
def skin_fixed4(
    rest: np.ndarray,
    table_offsets: np.ndarray,
    weights: np.ndarray,
    table: np.ndarray,
    out: np.ndarray,
    rows: np.ndarray = ...,
    /,
) -> None: ...
def joint_dual_quaternions(tolerance: float, matrices: np.ndarray, out: np.ndarray, /) -> bool: ...
def skin_dq_csr(
    rest: np.ndarray,
    indptr: np.ndarray,
    pair_index: np.ndarray,
    table_offsets: np.ndarray,
    weights: np.ndarray,
    pairs: np.ndarray,
    dual_quaternions: np.ndarray,
    stretch: np.ndarray,
    out: np.ndarray,
    rows: np.ndarray = ...,
    /,
) -> None: ...
def skin_dq_fixed4(
    rest: np.ndarray,
    pair_index: np.ndarray,
    table_offsets: np.ndarray,
    weights: np.ndarray,
    pairs: np.ndarray,
    dual_quaternions: np.ndarray,
    stretch: np.ndarray,
    out: np.ndarray,
    rows: np.ndarray = ...,
    /,
) -> None: ...
def skin_cor_csr(
    rest: np.ndarray,
    centres: np.ndarray,
    indptr: np.ndarray,
    pair_index: np.ndarray,
    table_offsets: np.ndarray,
    weights: np.ndarray,
    pairs: np.ndarray,
    table: np.ndarray,
    dual_quaternions: np.ndarray,
    out: np.ndarray,
    rows: np.ndarray = ...,
    /,
) -> None: ...
def skin_cor_fixed4(
    rest: np.ndarray,
    centres: np.ndarray,
    pair_index: np.ndarray,
    table_offsets: np.ndarray,
    weights: np.ndarray,
    pairs: np.ndarray,
    table: np.ndarray,
    dual_quaternions: np.ndarray,
    out: np.ndarray,
    rows: np.ndarray = ...,
    /,
) -> None: ...
def cor_accumulate(
    sigma: float,
    vertex_ab: np.ndarray,
    vertices: np.ndarray,
    triangle_cd: np.ndarray,
    triangles: np.ndarray,
    moments: np.ndarray,
    sums: np.ndarray,
    /,
) -> None: ...
def face_area_normals(
    points: np.ndarray, faces: np.ndarray, out: np.ndarray, rows: np.ndarray = ..., /
) -> None: ...
def sum_and_normalize(
    face_normals: np.ndarray,
    indptr: np.ndarray,
    incident_faces: np.ndarray,
    out: np.ndarray,
    rows: np.ndarray = ...,
    /,
) -> None: ...
def floats_within(bound: float, values: np.ndarray, out: np.ndarray = ..., /) -> bool: ...
def integer_range(values: np.ndarray, out: np.ndarray = ..., /) -> tuple[int, int]: ...
def bind_fixed4(
    num_joints: int,
    joints: np.ndarray,
    weights: np.ndarray,
    table_offsets: np.ndarray = ...,
    weights_out: np.ndarray = ...,
    row_sums: np.ndarray = ...,
    /,
) -> tuple[str | None, int, int, int]: ...
def bind_counts(
    num_joints: int, joints: np.ndarray, weights: np.ndarray, indptr: np.ndarray, /
) -> tuple[str | None, int, int]: ...
def bind_compact(
    num_joints: int,
    fixed: bool,
    joints: np.ndarray,
    weights: np.ndarray,
    indptr: np.ndarray,
    table_offsets: np.ndarray,
    weights_out: np.ndarray,
    row_sums: np.ndarray,
    /,
) -> None: ...
def parse_obj(
    text: np.ndarray, vertices: np.ndarray, triangles: np.ndarray, /
) -> tuple[int, int, bool]: ...
def parse_table(text: np.ndarray, columns: int, rows: np.ndarray, /) -> tuple[int, bool]: ...
def sample_tracks(
    tolerance: float,
    tracks: np.ndarray,
    keys: np.ndarray,
    values: np.ndarray,
    rest_translations: np.ndarray,
    rest_rotations: np.ndarray,
    rest_scales: np.ndarray,
    times: np.ndarray,
    translations: np.ndarray,
    rotations: np.ndarray,
    scales: np.ndarray,
    /,
) -> bool: ...
def graph_components(indptr: np.ndarray, targets: np.ndarray, labels: np.ndarray, /) -> int: ...
def nearest_segments(
    tolerance: float,
    points: np.ndarray,
    starts: np.ndarray,
    ends: np.ndarray,
    distance: np.ndarray,
    indptr: np.ndarray,
    segments: np.ndarray = ...,
    /,
) -> None: ...
def ldl_solve(
    indptr: np.ndarray,
    indices: np.ndarray,
    data: np.ndarray,
    diagonal: np.ndarray,
    x: np.ndarray,
    /,
) -> None: ...
def largest_weights(
    drop_below: float,
    k: int,
    columns: np.ndarray,
    indptr: np.ndarray,
    indices: np.ndarray = ...,
    data: np.ndarray = ...,
    /,
) -> None: ...
def segments_blocked(
    grid: np.ndarray,
    starts: np.ndarray,
    ends: np.ndarray,
    skip: np.ndarray,
    points: np.ndarray,
    faces: np.ndarray,
    dims: np.ndarray,
    indptr: np.ndarray,
    triangles: np.ndarray,
    out: np.ndarray,
    /,
) -> None: ...
def paint_sums(joint: int, locks: np.ndarray, *buffers: np.ndarray) -> None: ...
def paint_rows(joint: int, locks: np.ndarray, *buffers: np.ndarray) -> tuple[int, float]: ...
def edited_copy(*buffers: np.ndarray) -> None: ...
def edited_differ(*buffers: np.ndarray) -> None: ...
def faces_around(*buffers: np.ndarray) -> tuple[int, int]: ...
