"""The skeleton as a scene draws it: one glyph actor of joint spheres, one of bone boxes.

Their PolyData (``joints``, ``bones``) hold a point per joint or bone with its scale,
colour and (bones) orientation; a pose writes into them in place.
"""

from __future__ import annotations

import numpy as np
import pyvista as pv
from vtkmodules.vtkRenderingCore import vtkGlyph3DMapper

from skeleton_core import BoneBoxes, Rig

JOINT_COLOR = np.array([205, 214, 232], dtype=np.uint8)
# Non-joint nodes (glTF ancestors that carry the joints): smaller and dim, as the tree
# greys them; no bone is drawn from them.
CARRIER_COLOR = np.array([110, 116, 128], dtype=np.uint8)
CARRIER_SCALE = 0.6
BONE_COLOR = np.array([140, 160, 190], dtype=np.uint8)
HIGHLIGHT_COLOR = np.array([255, 160, 40], dtype=np.uint8)
JOINT_RADIUS_FRACTION = 0.025  # of the skeleton's bounding-box diagonal
BONE_WIDTH_FRACTION = 0.5  # of the joint radius
HIGHLIGHT_SCALE = 1.35


def joint_radius(rig: Rig) -> float:
    """About 2.5% of the bind-pose skeleton's bounding-box diagonal (mesh's if degenerate)."""
    joints = rig.skeleton.rest_world_transforms[:, :3, 3]
    diagonal = float(np.linalg.norm(np.ptp(joints, axis=0)))
    if diagonal == 0.0:
        diagonal = float(np.linalg.norm(np.ptp(rig.mesh.vertices, axis=0)))
    return JOINT_RADIUS_FRACTION * (diagonal or 1.0)


def _glyph_actor(
    points: pv.PolyData, source: pv.PolyData, orient: bool, scale_components: bool
) -> pv.Actor:
    """One actor drawing ``source`` at every point, scaled, oriented and coloured per point."""
    mapper = vtkGlyph3DMapper()
    mapper.SetInputData(points)
    mapper.SetSourceData(source)
    mapper.SetScaleArray("scale")
    if scale_components:
        mapper.SetScaleModeToScaleByVectorComponents()
    else:
        mapper.SetScaleModeToScaleByMagnitude()
    mapper.SetOrient(orient)
    if orient:
        mapper.SetOrientationArray("orientation")
        mapper.SetOrientationModeToQuaternion()
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectColorArray("color")
    mapper.SetColorModeToDirectScalars()
    mapper.ScalarVisibilityOn()
    actor = pv.Actor(mapper=mapper)
    actor.prop.specular = 0.4
    actor.prop.specular_power = 30
    return actor


class SkeletonActors:
    """Joint spheres and bone boxes of ``rig`` on ``plotter``, ``radius`` the joints'."""

    def __init__(self, plotter: pv.BasePlotter, rig: Rig, radius: float) -> None:
        self.radius = radius
        self.boxes = BoneBoxes(rig.skeleton, rig.weighted_joints)
        self._carriers = ~rig.skeleton.is_joint
        self.joints = pv.PolyData(rig.skeleton.rest_world_transforms[:, :3, 3].copy())
        self.joints.point_data["scale"] = np.full(rig.num_joints, radius)
        self.joints.point_data["color"] = np.tile(JOINT_COLOR, (rig.num_joints, 1))

        count = len(self.boxes)
        self.bones = pv.PolyData(np.zeros((count, 3)))
        if count:  # pyvista refuses empty arrays; a rig of zero-length bones has none
            self.bones.point_data["orientation"] = np.tile([1.0, 0.0, 0.0, 0.0], (count, 1))
            width = BONE_WIDTH_FRACTION * radius
            self.bones.point_data["scale"] = np.column_stack(
                [self.boxes.lengths, np.full(count, width), np.full(count, width)]
            )
            self.bones.point_data["color"] = np.tile(BONE_COLOR, (count, 1))

        sphere = pv.Sphere(radius=1.0, theta_resolution=24, phi_resolution=16)
        self.joints_actor = _glyph_actor(self.joints, sphere, orient=False, scale_components=False)
        self.bones_actor = _glyph_actor(self.bones, pv.Cube(), orient=True, scale_components=True)
        plotter.add_actor(self.joints_actor, name="joints", reset_camera=False, render=False)
        plotter.add_actor(self.bones_actor, name="bones", reset_camera=False, render=False)

    def place(self, world: np.ndarray) -> None:
        """Joints and bones at (J, 4, 4) ``world`` transforms, in place."""
        self.joints.points[:] = world[:, :3, 3]
        centers, orientations, lengths = self.boxes.frames(world)
        if len(centers):
            self.bones.points[:] = centers
            self.bones.point_data["orientation"][:] = orientations
            self.bones.point_data["scale"][:, 0] = lengths  # world lengths: scales may pose

    def show(self, visible: bool, joint: int) -> None:
        """Shown or hidden; ``joint`` and the bones leaving it highlighted."""
        self.joints_actor.visibility = visible
        self.bones_actor.visibility = visible
        colors = self.joints.point_data["color"]
        colors[:] = JOINT_COLOR
        colors[self._carriers] = CARRIER_COLOR
        colors[joint] = HIGHLIGHT_COLOR
        scale = self.joints.point_data["scale"]
        scale[:] = self.radius
        scale[self._carriers] = self.radius * CARRIER_SCALE
        scale[joint] = self.radius * HIGHLIGHT_SCALE
        if len(self.boxes):
            bone_colors = self.bones.point_data["color"]
            bone_colors[:] = BONE_COLOR
            bone_colors[self.boxes.parents == joint] = HIGHLIGHT_COLOR
