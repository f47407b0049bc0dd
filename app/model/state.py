"""The viewer's state, free of Qt and VTK: the rig, the pose, the selection, the mode,
and the skinning methods.

Widgets and the viewport observe it through psygnal signals, as napari's layer
models are observed; nothing here knows who is listening.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from psygnal import Signal

from skeleton_core import DEFORMERS, Pose, Poses, Rig


class DisplayMode(Enum):
    SKELETON = "skeleton"
    MESH = "mesh"
    BOTH = "both"
    WEIGHTS = "weights"
    DOMINANT = "dominant"
    DIFFERENCE = "difference"
    AREA_CHANGE = "area-change"

    @property
    def label(self) -> str:
        return _LABELS[self]

    @property
    def shows_skeleton(self) -> bool:
        return self in (DisplayMode.SKELETON, DisplayMode.BOTH)

    @property
    def shows_mesh(self) -> bool:
        return self is not DisplayMode.SKELETON


_LABELS = {
    DisplayMode.SKELETON: "Skeleton",
    DisplayMode.MESH: "Mesh",
    DisplayMode.BOTH: "Mesh + skeleton",
    DisplayMode.WEIGHTS: "Weights",
    DisplayMode.DOMINANT: "Dominant joint",
    DisplayMode.DIFFERENCE: "Difference",
    DisplayMode.AREA_CHANGE: "Area change",
}

COLORMAPS = ("viridis", "magma", "cividis", "plasma", "turbo")
# The world axis the views take as up: glTF's and 6.837's "y", or "z" for a file that
# breaks the rule (the user's choice; never guessed from the shape).
UP_AXES = ("y", "z")

# The skinning methods the window offers, in menu order, with their short names.
METHOD_LABELS = {"lbs": "LBS", "dqs": "DQS", "cor": "CoR"}
METHOD_NAMES = {
    "lbs": "linear blend skinning",
    "dqs": "dual quaternion skinning",
    "cor": "optimized centres of rotation",
}


def method_label(method: str) -> str:
    """ "LBS", "DQS", "CoR": a method's short name (its registered name, upper-cased, for
    one the table does not know)."""
    return METHOD_LABELS.get(method, method.upper())


def check_method(method: str) -> str:
    """``method`` if it names a registered deformer; ValueError naming them otherwise."""
    if not isinstance(method, str) or method not in DEFORMERS:
        known = ", ".join(DEFORMERS)
        raise ValueError(f"unknown skinning method {method!r}; choose from {known}")
    return method


def to_radians(degrees) -> np.ndarray:
    """Degrees (spin boxes, pose files) to the core's radians: the one conversion."""
    return np.radians(np.asarray(degrees, dtype=np.float64))


def to_degrees(radians) -> np.ndarray:
    return np.degrees(np.asarray(radians, dtype=np.float64))


@dataclass(frozen=True)
class ShownPose:
    """A pose as it is drawn: ``pose`` (a Pose, or (J, 3) Euler radians about the rest
    pose) and the morph weights a clip samples with it (target-set index -> (M,); empty:
    the rig's defaults).

    What the viewport draws, Save Image renders, Export Posed Mesh and the .glb write,
    and ``--report``, ``--movie``, ``--frames`` and ``--export-frames`` measure or write,
    is ``skin`` of one of these: ``ViewerState.shown()`` for the pose on screen,
    ``clip_frame`` for a clip's frames.
    """

    pose: Pose | np.ndarray
    morph_weights: Mapping[int, np.ndarray] = field(default_factory=dict)

    def skin(self, rig: Rig, method: str = "lbs", out: np.ndarray | None = None) -> np.ndarray:
        """(N, 3) float32: ``rig``'s skin posed by ``method`` (into ``out`` if given), as
        the viewport's mesh holds it."""
        return rig.skin(self.pose, out=out, method=method, morph_weights=self.morph_weights)

    def world_transforms(self, rig: Rig) -> np.ndarray:
        """(J, 4, 4): the joints' world transforms at this pose."""
        return rig.skeleton.world_transforms(self.pose)


def clip_frame(poses: Poses, k: int) -> ShownPose:
    """Frame ``k`` of poses sampled from a clip, with its morph weights."""
    return ShownPose(poses.pose(k), poses.morph(k))


class ViewerState:
    """What is shown: one rig, its pose ((J, 3) radians), a selected joint, a display mode.

    Every field is a property: reading is free, and a change goes through one setter
    that validates it and emits its signal (none if the value is unchanged), as
    napari's evented models do. ``rig`` and ``pose`` are read-only: ``set_rig``,
    ``set_pose`` and ``set_rotation`` replace them.

    Degrees exist only at the edges (spin boxes, pose files); ``to_radians`` and
    ``to_degrees`` are the one place they are converted.

    ``skinning_method`` poses the skin; ``reference_method`` is what the difference
    map measures from. Both are names in ``skeleton_core.DEFORMERS``, LBS by default,
    and are kept when another rig opens.
    """

    rig_changed = Signal()
    pose_changed = Signal()
    selection_changed = Signal(int)
    display_mode_changed = Signal(object)
    colormap_changed = Signal(str)
    up_axis_changed = Signal(str)
    skinning_method_changed = Signal(str)
    reference_method_changed = Signal(str)
    weights_changed = Signal()

    def __init__(self) -> None:
        self._rig: Rig | None = None
        self._pose = np.zeros((0, 3))
        self._base: Pose | None = None  # the sampled pose playback shows, if any
        self._morph_weights: dict[int, np.ndarray] = {}  # and its morph weights
        self._base_euler = np.zeros((0, 3))
        self._selected_joint = 0
        self._display_mode = DisplayMode.BOTH
        self._colormap = COLORMAPS[0]
        self._up_axis = "y"
        self._skinning_method = "lbs"
        self._reference_method = "lbs"

    # --- rig -----------------------------------------------------------------

    @property
    def rig(self) -> Rig | None:
        """The rig shown, read-only: ``set_rig`` replaces it (and resets the pose)."""
        return self._rig

    def set_rig(self, rig: Rig) -> None:
        """Show ``rig`` in its bind pose with its root's first child selected, or, if
        that is not a joint of the skin (a glTF carrier node), the first joint below."""
        pose = np.zeros((rig.num_joints, 3))
        skeleton = rig.skeleton
        children = skeleton.children[skeleton.root]
        selected = int(children[0] if children else skeleton.root)
        if not skeleton.is_joint[selected]:
            joints = [j for j in skeleton.order if skeleton.is_joint[j] and j != skeleton.root]
            selected = int(joints[0]) if joints else selected
        self._rig, self._pose = rig, pose
        self._base, self._base_euler = None, pose
        self._morph_weights = {}
        self._selected_joint = selected
        self.rig_changed.emit()
        self.selection_changed.emit(self._selected_joint)

    def set_weights_rig(self, rig: Rig) -> None:
        """Show ``rig``, the shown rig with other weights (a repair, its undo): same
        skeleton and mesh objects. Pose, selection and everything else stay; one
        ``weights_changed``, none if it is the rig shown."""
        current = self._rig
        if current is None:
            raise ValueError("no rig is shown: open one before changing its weights")
        if rig.skeleton is not current.skeleton or rig.mesh is not current.mesh:
            raise ValueError("new weights must bind the shown rig's own skeleton and mesh")
        if rig is not current:
            self._rig = rig
            self.weights_changed.emit()

    @property
    def num_joints(self) -> int:
        return len(self._pose)

    # --- pose ----------------------------------------------------------------

    @property
    def pose(self) -> np.ndarray:
        """The current pose, (J, 3) radians, read-only."""
        view = self._pose.view()
        view.flags.writeable = False
        return view

    def set_pose(self, angles: np.ndarray) -> None:
        """Replace the whole pose, (J, 3) radians."""
        angles = np.asarray(angles, dtype=np.float64)
        if angles.shape != self._pose.shape:
            raise ValueError(f"pose must have shape {self._pose.shape}, got {angles.shape}")
        if not np.all(np.isfinite(angles)):
            raise ValueError("pose angles must be finite")
        if np.array_equal(angles, self._pose):
            return
        self._pose = angles.copy()
        self.pose_changed.emit()

    @property
    def base_pose(self) -> Pose | None:
        """The pose playback sampled from a clip (translations and scales included),
        or None: ``pose`` then is the whole pose, rotations about the rest pose."""
        return self._base

    def set_base_pose(
        self, pose: Pose | None, morph_weights: dict[int, np.ndarray] | None = None
    ) -> None:
        """Show a sampled ``pose``: ``pose`` becomes its Euler angles (what the spin
        boxes show), and its translations and scales are drawn too, with the clip's
        ``morph_weights`` (target-set index -> (M,), see ``Rig.skin``) if it drives any.
        None drops it (and the morph weights) and keeps the angles. One ``pose_changed``."""
        if pose is None:
            if self._base is not None or self._morph_weights:
                self._base, self._morph_weights = None, {}
                self.pose_changed.emit()
            return
        if self._rig is None or pose.num_joints != self.num_joints:
            raise ValueError(f"a {pose.num_joints}-joint pose for {self.num_joints} joints")
        morph_weights = {k: np.array(w, dtype=np.float64) for k, w in (morph_weights or {}).items()}
        same_morph = morph_weights.keys() == self._morph_weights.keys() and all(
            np.array_equal(w, self._morph_weights[k]) for k, w in morph_weights.items()
        )
        if self._base is not None and pose == self._base and same_morph:
            return
        euler = pose.to_euler(self._rig.skeleton)
        euler.flags.writeable = False
        self._base, self._base_euler, self._pose = pose, euler, euler.copy()
        self._morph_weights = morph_weights
        self.pose_changed.emit()

    @property
    def morph_weights(self) -> dict[int, np.ndarray]:
        """The morph weights of the sampled pose shown (empty: the rig's defaults)."""
        return self._morph_weights

    def shown_pose(self) -> Pose | np.ndarray:
        """What is drawn: the (J, 3) Euler ``pose``, or, with a base pose, that Pose with
        the rotations of the joints edited since it was sampled replaced by their angles
        (the others keep the sampled quaternions exactly)."""
        base = self._base
        if base is None:
            return self.pose
        edited = np.any(self._pose != self._base_euler, axis=1)
        if not edited.any():
            return base
        rotations = base.rotations.copy()
        rotations[edited] = self._rig.skeleton.pose_from_euler(self._pose).rotations[edited]
        return Pose(rotations, base.translations, base.scales)

    def shown(self) -> ShownPose:
        """What is drawn, morph weights included: ``shown_pose()`` and ``morph_weights``.
        Everything that draws or writes the posed skin starts here."""
        return ShownPose(self.shown_pose(), self._morph_weights)

    def posed_points(self, out: np.ndarray | None = None) -> np.ndarray:
        """(N, 3) float32: the skin on screen, ``shown()`` posed by ``skinning_method``."""
        return self.shown().skin(self._rig, self._skinning_method, out)

    def set_rotation(self, joint: int, radians: np.ndarray) -> None:
        """Set one joint's (rx, ry, rz) in radians."""
        radians = np.asarray(radians, dtype=np.float64)
        if np.array_equal(self._pose[joint], radians):
            return
        if not np.all(np.isfinite(radians)):
            raise ValueError("rotation angles must be finite")
        self._pose = self._pose.copy()  # views handed out earlier keep the old pose
        self._pose[joint] = radians
        self.pose_changed.emit()

    def rotation_degrees(self, joint: int) -> np.ndarray:
        """One joint's (rx, ry, rz) in degrees."""
        return to_degrees(self._pose[joint])

    def set_rotation_degrees(self, joint: int, degrees: np.ndarray) -> None:
        self.set_rotation(joint, to_radians(degrees))

    def pose_degrees(self) -> np.ndarray:
        """The whole pose in degrees, (J, 3)."""
        return to_degrees(self._pose)

    # --- selection and display -----------------------------------------------

    @property
    def selected_joint(self) -> int:
        """The selected joint's index; assigning it is ``select_joint``."""
        return self._selected_joint

    @selected_joint.setter
    def selected_joint(self, joint: int) -> None:
        self.select_joint(joint)

    def select_joint(self, joint: int) -> None:
        if isinstance(joint, bool) or not isinstance(joint, numbers.Integral):
            raise TypeError(f"a joint index is an integer, not {joint!r}")
        if not 0 <= joint < self.num_joints:
            raise IndexError(f"joint {joint} outside 0..{self.num_joints - 1}")
        joint = int(joint)
        if joint != self._selected_joint:
            self._selected_joint = joint
            self.selection_changed.emit(joint)

    @property
    def display_mode(self) -> DisplayMode:
        """What is drawn; assigning it (a DisplayMode or its value) is ``set_display_mode``."""
        return self._display_mode

    @display_mode.setter
    def display_mode(self, mode: DisplayMode | str) -> None:
        self.set_display_mode(mode)

    def set_display_mode(self, mode: DisplayMode | str) -> None:
        mode = DisplayMode(mode)
        if mode is not self._display_mode:
            self._display_mode = mode
            self.display_mode_changed.emit(mode)

    @property
    def colormap(self) -> str:
        """The weights colour map, one of COLORMAPS; assigning it is ``set_colormap``."""
        return self._colormap

    @colormap.setter
    def colormap(self, name: str) -> None:
        self.set_colormap(name)

    def set_colormap(self, name: str) -> None:
        if name not in COLORMAPS:
            raise ValueError(f"unknown colour map {name!r}; choose from {', '.join(COLORMAPS)}")
        if name != self._colormap:
            self._colormap = name
            self.colormap_changed.emit(name)

    @property
    def up_axis(self) -> str:
        """The world axis the views take as up, one of UP_AXES ("y" by default)."""
        return self._up_axis

    def set_up_axis(self, axis: str) -> None:
        if axis not in UP_AXES:
            raise ValueError(f"unknown up axis {axis!r}; choose from {', '.join(UP_AXES)}")
        if axis != self._up_axis:
            self._up_axis = axis
            self.up_axis_changed.emit(axis)

    # --- skinning methods ------------------------------------------------------

    @property
    def skinning_method(self) -> str:
        """The method posing the skin ("lbs", "dqs", "cor"); assigning it is
        ``set_skinning_method``."""
        return self._skinning_method

    @skinning_method.setter
    def skinning_method(self, method: str) -> None:
        self.set_skinning_method(method)

    def set_skinning_method(self, method: str) -> None:
        if check_method(method) != self._skinning_method:
            self._skinning_method = method
            self.skinning_method_changed.emit(method)

    @property
    def reference_method(self) -> str:
        """The method the difference map compares with; assigning it is
        ``set_reference_method``."""
        return self._reference_method

    @reference_method.setter
    def reference_method(self, method: str) -> None:
        self.set_reference_method(method)

    def set_reference_method(self, method: str) -> None:
        if check_method(method) != self._reference_method:
            self._reference_method = method
            self.reference_method_changed.emit(method)
