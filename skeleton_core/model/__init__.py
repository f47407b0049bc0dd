"""The rig model: skeleton, pose, mesh, weights and the rig that binds them."""

from .matrix_stack import MatrixStack
from .mesh import Mesh, MeshPart
from .pose import Pose
from .rig import Rig, WeightsReport
from .skeleton import Skeleton, SkeletonError

__all__ = [
    "MatrixStack",
    "Mesh",
    "MeshPart",
    "Pose",
    "Rig",
    "Skeleton",
    "SkeletonError",
    "WeightsReport",
]
