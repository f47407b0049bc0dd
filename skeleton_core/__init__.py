"""Rigscope's engine: the rig model, its file formats, forward kinematics and skinning.

Pure numpy (with scipy and compiled C kernels): no Qt, no VTK.

- ``model``: Skeleton, Pose, Mesh, Rig;
- ``io``: the file formats;
- ``deform``: the skinning methods behind one seam, normals, the posed skin;
- ``native``: the compiled kernels' typed face;
- ``weights``: diagnostics, repairs and statistics of skin weights (needs scipy, so it
  is not imported with the package: ``from skeleton_core.weights import diagnose``).
"""

from .animation import Clip, KeyedClip, Poses, Track
from .deform import DEFORMERS, Deformer, Influences, SkinWeights, VertexNormals
from .deform.posed_mesh import PosedMesh
from .errors import RigFormatError
from .io import (
    load_animations,
    load_rig,
    read_attach,
    read_clip,
    read_obj,
    read_pose,
    read_skel,
    rig_paths,
    write_attach,
    write_clip,
    write_glb,
    write_obj,
    write_pose,
    write_skel,
    write_usd,
)
from .model import MatrixStack, Mesh, MeshPart, Pose, Rig, Skeleton, SkeletonError, WeightsReport
from .model.bone_boxes import BoneBoxes
from .model.transforms import euler_xyz_to_matrix

__all__ = [
    "DEFORMERS",
    "BoneBoxes",
    "Clip",
    "Deformer",
    "Influences",
    "KeyedClip",
    "MatrixStack",
    "Mesh",
    "MeshPart",
    "Pose",
    "PosedMesh",
    "Poses",
    "Rig",
    "RigFormatError",
    "Skeleton",
    "SkeletonError",
    "SkinWeights",
    "Track",
    "VertexNormals",
    "WeightsReport",
    "euler_xyz_to_matrix",
    "load_animations",
    "load_rig",
    "read_attach",
    "read_clip",
    "read_obj",
    "read_pose",
    "read_skel",
    "rig_paths",
    "write_attach",
    "write_clip",
    "write_glb",
    "write_obj",
    "write_pose",
    "write_skel",
    "write_usd",
]
