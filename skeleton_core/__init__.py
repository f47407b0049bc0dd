"""Rigscope's engine: rig formats, forward kinematics and linear blend skinning.

Pure numpy (with scipy and compiled C kernels): no Qt, no VTK.
"""

from .attach_format import read_attach, write_attach
from .errors import RigFormatError
from .matrix_stack import MatrixStack
from .mesh import Mesh
from .normals import VertexNormals
from .obj_format import read_obj, write_obj
from .pose_file import read_pose, write_pose
from .posed_mesh import PosedMesh
from .rig import Rig, WeightsReport, load_rig, rig_paths
from .skel_format import read_skel, write_skel
from .skeleton import Skeleton, SkeletonError
from .transforms import euler_xyz_to_matrix

__all__ = [
    "MatrixStack",
    "Mesh",
    "PosedMesh",
    "Rig",
    "RigFormatError",
    "Skeleton",
    "SkeletonError",
    "VertexNormals",
    "WeightsReport",
    "euler_xyz_to_matrix",
    "load_rig",
    "read_attach",
    "read_obj",
    "read_pose",
    "read_skel",
    "rig_paths",
    "write_attach",
    "write_obj",
    "write_pose",
    "write_skel",
]
