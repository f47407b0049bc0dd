"""The rig model: skeleton, pose, mesh, weights and the rig that binds them."""

from .matrix_stack import MatrixStack
from .mesh import Mesh
from .pose import Pose
from .rig import Rig, WeightsReport
from .skeleton import Skeleton, SkeletonError

__all__ = ["MatrixStack", "Mesh", "Pose", "Rig", "Skeleton", "SkeletonError", "WeightsReport"]
