"""The viewer's state, free of Qt and VTK: the one model of what is shown (the rig, the
pose and its morph weights, the selection, the mode, the colour map, the skinning
methods, the up axis and the highlighted vertices).

Its fields are declared once, as a dataclass, and evented by psygnal as napari's
EventedModel is: assigning ``state.colormap`` emits ``state.events.colormap(new, old)``.
Widgets and the scene observe ``state.events``; nothing here knows who is listening.
"""

from __future__ import annotations

import numbers
import operator
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar

import numpy as np
from psygnal import Signal, SignalGroup, SignalGroupDescriptor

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

    @property
    def is_map(self) -> bool:
        """A map of the skin's distortion, computed from the skin on screen."""
        return self in (DisplayMode.DIFFERENCE, DisplayMode.AREA_CHANGE)

    @property
    def colours_skin(self) -> bool:
        """The skin is coloured by a value per vertex (weights, joints or a map)."""
        return self in (DisplayMode.WEIGHTS, DisplayMode.DOMINANT) or self.is_map

    @property
    def has_scale(self) -> bool:
        """A colour bar and legend say what the colours mean (weights or a map)."""
        return self is DisplayMode.WEIGHTS or self.is_map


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


# The difference map's reference that is not a method: the skin posed by the skinning
# method but with the weights shown before the last weight change (``previous_rig``).
PREVIOUS_WEIGHTS = "previous"
PREVIOUS_LABEL = "weights before"


def method_label(method: str) -> str:
    """ "LBS", "DQS", "CoR": a method's short name (its registered name, upper-cased, for
    one the table does not know); "weights before" for PREVIOUS_WEIGHTS."""
    if method == PREVIOUS_WEIGHTS:
        return PREVIOUS_LABEL
    return METHOD_LABELS.get(method, method.upper())


def check_method(method: str) -> str:
    """``method`` if it names a registered deformer; ValueError naming them otherwise."""
    if not isinstance(method, str) or method not in DEFORMERS:
        known = ", ".join(DEFORMERS)
        raise ValueError(f"unknown skinning method {method!r}; choose from {known}")
    return method


# What a rig's file asks of its skinning (``Rig.skinning_method``) that LBS is not: the
# method to start in (None: keep the one chosen) and what to tell the user.
_FILE_METHODS = {
    "dqs": ("dqs", "the file asks for dual quaternions (DQS)"),
    "blended": (None, "the file asks for a per-point blend of DQS and LBS, which is not read"),
    "mixed": (None, "the file's meshes ask for different skinning methods"),
}


def file_skinning(rig: Rig) -> tuple[str | None, str]:
    """The method ``rig``'s file asks to be skinned by, where it is one of ours and not
    LBS (the default), else None; and a line saying so ("" when there is nothing to say:
    the file asks for LBS or says nothing)."""
    return _FILE_METHODS.get(rig.skinning_method, (None, ""))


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

    def rest_points(self, rig: Rig) -> np.ndarray | None:
        """(N, 3) float32: the rest points ``skin`` deforms, morphed by the morph weights;
        None when the rig's own are (no morph weights, or no morph targets)."""
        if not self.morph_weights or not rig.morph_targets:
            return None
        return rig.morphed_rest_points(self.morph_weights)


def clip_frame(poses: Poses, k: int) -> ShownPose:
    """Frame ``k`` of poses sampled from a clip, with its morph weights."""
    return ShownPose(poses.pose(k), poses.morph(k))


def same_morph_weights(a: Mapping[int, np.ndarray], b: Mapping[int, np.ndarray]) -> bool:
    """Whether two morph-weight maps (target-set index -> (M,)) are equal."""
    return a.keys() == b.keys() and all(np.array_equal(w, b[k]) for k, w in a.items())


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


def _check_joint(state: ViewerState, joint: Any) -> int:
    if isinstance(joint, bool) or not isinstance(joint, numbers.Integral):
        raise TypeError(f"a joint index is an integer, not {joint!r}")
    if not 0 <= joint < state.num_joints:
        raise IndexError(f"joint {joint} outside 0..{state.num_joints - 1}")
    return int(joint)


def _check_reference(_: ViewerState, reference: Any) -> str:
    return reference if reference == PREVIOUS_WEIGHTS else check_method(reference)


def _check_colormap(_: ViewerState, name: Any) -> str:
    if name not in COLORMAPS:
        raise ValueError(f"unknown colour map {name!r}; choose from {', '.join(COLORMAPS)}")
    return name


def _check_up_axis(_: ViewerState, axis: Any) -> str:
    if axis not in UP_AXES:
        raise ValueError(f"unknown up axis {axis!r}; choose from {', '.join(UP_AXES)}")
    return axis


def _check_vertices(state: ViewerState, vertices: Any) -> np.ndarray:
    vertices = np.unique(np.asarray(vertices, dtype=np.int64).ravel())
    count = state.rig.num_vertices if state.rig is not None else 0
    if len(vertices) and (vertices[0] < 0 or vertices[-1] >= count):
        raise ValueError("highlighted vertices must be vertices of the skin shown")
    return _read_only(vertices)


# The checks run on every assignment of a field (the value stored is what they return).
_CHECKS = {
    "selected_joint": _check_joint,
    "display_mode": lambda _, mode: DisplayMode(mode),
    "colormap": _check_colormap,
    "up_axis": _check_up_axis,
    "skinning_method": lambda _, method: check_method(method),
    "reference_method": _check_reference,
    "highlighted_vertices": _check_vertices,
}
# The fields only the state's methods write, and the method to use.
_READ_ONLY = {
    "rig": "set_rig or set_weights_rig",
    "previous_rig": "set_weights_rig",
    "pose": "set_pose or set_rotation",
    "base_pose": "set_base_pose",
    "morph_weights": "set_base_pose",
}


class StateEvents(SignalGroup):
    """``state.events``: one signal per field (emitting (new, old)), and ``weights``:
    the rig was replaced by the same skeleton and mesh with other weights."""

    weights = Signal(object, object)


@dataclass(init=False, eq=False)
class ViewerState:
    """What is shown: one rig, its pose ((J, 3) radians), a selected joint, a display mode.

    Each field is evented: assigning one that changes emits ``events.<field>(new, old)``
    once, after its check (a mode may be given by value; a bad value raises and emits
    nothing). ``rig``, ``pose``, ``base_pose`` and ``morph_weights`` are read-only:
    ``set_rig``, ``set_weights_rig``, ``set_pose``, ``set_rotation`` and
    ``set_base_pose`` replace them and emit ``events.rig``, ``events.weights`` or
    ``events.pose`` (the one event of what is drawn: angles, base pose, morph weights).

    Degrees exist only at the edges (spin boxes, pose files); ``to_radians`` and
    ``to_degrees`` are the one place they are converted.

    ``skinning_method`` poses the skin; ``reference_method`` is what the difference
    map measures from. Both are names in ``skeleton_core.DEFORMERS``, LBS by default,
    and are kept when another rig opens; the reference may also be PREVIOUS_WEIGHTS:
    the skin posed by the skinning method with ``previous_rig``'s weights, the rig shown
    before the last weight change (a repair, automatic weights, a stroke, an undo of
    one; None until one, and when another rig opens). ``highlighted_vertices`` ((K,) int64, sorted,
    read-only) are a weight finding's, drawn over the skin; another rig clears them.
    """

    events: ClassVar[SignalGroupDescriptor] = SignalGroupDescriptor(
        signal_group_class=StateEvents,
        equality_operators={
            "rig": operator.is_,
            "previous_rig": operator.is_,
            "pose": np.array_equal,
            "highlighted_vertices": np.array_equal,
        },
        # Parts of what ``events.pose`` announces, not signals of their own.
        signal_aliases={"base_pose": None, "morph_weights": None},
    )

    rig: Rig | None
    previous_rig: Rig | None  # the rig shown before the last weight change
    pose: np.ndarray  # (J, 3) radians, read-only
    base_pose: Pose | None  # the sampled pose playback shows, if any
    morph_weights: dict[int, np.ndarray]  # and its morph weights
    selected_joint: int
    display_mode: DisplayMode
    colormap: str
    up_axis: str
    skinning_method: str
    reference_method: str
    highlighted_vertices: np.ndarray

    def __init__(self) -> None:
        empty = _read_only(np.zeros((0, 3)))
        self._write(rig=None, previous_rig=None)
        self._write(pose=empty, base_pose=None, morph_weights={}, selected_joint=0)
        self._write(display_mode=DisplayMode.BOTH, colormap=COLORMAPS[0], up_axis="y")
        self._write(skinning_method="lbs", reference_method="lbs")
        self._write(highlighted_vertices=_read_only(np.zeros(0, dtype=np.int64)))
        self._base_euler = empty  # the angles of base_pose, to spot edited joints

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _READ_ONLY:
            raise AttributeError(f"{name} is read-only: use {_READ_ONLY[name]}")
        check = _CHECKS.get(name)
        super().__setattr__(name, value if check is None else check(self, value))

    def _write(self, **fields: Any) -> None:
        """Store fields as they are, unchecked and silent: the caller emits."""
        for name, value in fields.items():
            object.__setattr__(self, name, value)

    # --- rig -----------------------------------------------------------------

    def set_rig(self, rig: Rig) -> None:
        """Show ``rig`` in its bind pose with its root's first child selected, or, if
        that is not a joint of the skin (a glTF carrier node), the first joint below.
        Emits ``rig``, then ``selected_joint``, then ``highlighted_vertices`` if some
        were highlighted (they are cleared)."""
        pose = _read_only(np.zeros((rig.num_joints, 3)))
        skeleton = rig.skeleton
        children = skeleton.children[skeleton.root]
        selected = int(children[0] if children else skeleton.root)
        if not skeleton.is_joint[selected]:
            joints = [j for j in skeleton.order if skeleton.is_joint[j] and j != skeleton.root]
            selected = int(joints[0]) if joints else selected
        old_rig, old_joint, old_vertices = self.rig, self.selected_joint, self.highlighted_vertices
        self._write(rig=rig, pose=pose, base_pose=None, morph_weights={}, selected_joint=selected)
        self._write(previous_rig=None)  # quietly: events.rig says the rest is new
        self._write(highlighted_vertices=_read_only(np.zeros(0, dtype=np.int64)))
        self._base_euler = pose
        self.events.rig.emit(rig, old_rig)
        self.events.selected_joint.emit(selected, old_joint)
        if len(old_vertices):
            self.events.highlighted_vertices.emit(self.highlighted_vertices, old_vertices)

    def set_weights_rig(self, rig: Rig, previous: Rig | None = None) -> None:
        """Show ``rig``, the shown rig with other weights (a repair, its undo): same
        skeleton and mesh objects. Pose, selection and everything else stay; one
        ``events.weights``, none if it is the rig shown. ``previous`` (a rig of the same
        skeleton and mesh) becomes ``previous_rig``, emitting its event after the
        weights'; None keeps it (a brush stroke's live steps)."""
        current = self.rig
        if current is None:
            raise ValueError("no rig is shown: open one before changing its weights")
        for other in (rig, previous or rig):
            if other.skeleton is not current.skeleton or other.mesh is not current.mesh:
                raise ValueError("new weights must bind the shown rig's own skeleton and mesh")
        old_previous = self.previous_rig
        if previous is not None:
            self._write(previous_rig=previous)
        if rig is not current:
            self._write(rig=rig)
            self.events.weights.emit(rig, current)
        if self.previous_rig is not old_previous:
            self.events.previous_rig.emit(self.previous_rig, old_previous)

    @property
    def num_joints(self) -> int:
        return len(self.pose)

    # --- pose ----------------------------------------------------------------

    def _show_angles(self, angles: np.ndarray) -> None:
        """Store (J, 3) radians the state owns and emit ``pose``."""
        old = self.pose
        self._write(pose=_read_only(angles))
        self.events.pose.emit(self.pose, old)

    def set_pose(self, angles: np.ndarray) -> None:
        """Replace the whole pose, (J, 3) radians."""
        angles = np.asarray(angles, dtype=np.float64)
        if angles.shape != self.pose.shape:
            raise ValueError(f"pose must have shape {self.pose.shape}, got {angles.shape}")
        if not np.all(np.isfinite(angles)):
            raise ValueError("pose angles must be finite")
        if not np.array_equal(angles, self.pose):
            self._show_angles(angles.copy())

    def set_base_pose(
        self, pose: Pose | None, morph_weights: dict[int, np.ndarray] | None = None
    ) -> None:
        """Show a sampled ``pose``: ``pose`` becomes its Euler angles (what the spin
        boxes show), and its translations and scales are drawn too, with the clip's
        ``morph_weights`` (target-set index -> (M,), see ``Rig.skin``) if it drives any.
        None drops it (and the morph weights) and keeps the angles. One ``events.pose``."""
        if pose is None:
            if self.base_pose is not None or self.morph_weights:
                self._write(base_pose=None, morph_weights={})
                self.events.pose.emit(self.pose, self.pose)
            return
        if self.rig is None or pose.num_joints != self.num_joints:
            raise ValueError(f"a {pose.num_joints}-joint pose for {self.num_joints} joints")
        morph_weights = {k: np.array(w, dtype=np.float64) for k, w in (morph_weights or {}).items()}
        same_morph = same_morph_weights(morph_weights, self.morph_weights)
        if self.base_pose is not None and pose == self.base_pose and same_morph:
            return
        euler = _read_only(pose.to_euler(self.rig.skeleton))
        self._write(base_pose=pose, morph_weights=morph_weights)
        self._base_euler = euler
        self._show_angles(euler.copy())

    def shown_pose(self) -> Pose | np.ndarray:
        """What is drawn: the (J, 3) Euler ``pose``, or, with a base pose, that Pose with
        the rotations of the joints edited since it was sampled replaced by their angles
        (the others keep the sampled quaternions exactly)."""
        base = self.base_pose
        if base is None:
            return self.pose
        edited = np.any(self.pose != self._base_euler, axis=1)
        if not edited.any():
            return base
        rotations = base.rotations.copy()
        rotations[edited] = self.rig.skeleton.pose_from_euler(self.pose).rotations[edited]
        return Pose(rotations, base.translations, base.scales)

    def shown(self) -> ShownPose:
        """What is drawn, morph weights included: ``shown_pose()`` and ``morph_weights``.
        Everything that draws or writes the posed skin starts here."""
        return ShownPose(self.shown_pose(), self.morph_weights)

    def posed_points(self, out: np.ndarray | None = None) -> np.ndarray:
        """(N, 3) float32: the skin on screen, ``shown()`` posed by ``skinning_method``."""
        return self.shown().skin(self.rig, self.skinning_method, out)

    def set_rotation(self, joint: int, radians: np.ndarray) -> None:
        """Set one joint's (rx, ry, rz) in radians."""
        radians = np.asarray(radians, dtype=np.float64)
        if np.array_equal(self.pose[joint], radians):
            return
        if not np.all(np.isfinite(radians)):
            raise ValueError("rotation angles must be finite")
        pose = self.pose.copy()  # views handed out earlier keep the old pose
        pose[joint] = radians
        self._show_angles(pose)

    def rotation_degrees(self, joint: int) -> np.ndarray:
        """One joint's (rx, ry, rz) in degrees."""
        return to_degrees(self.pose[joint])

    def set_rotation_degrees(self, joint: int, degrees: np.ndarray) -> None:
        self.set_rotation(joint, to_radians(degrees))

    def pose_degrees(self) -> np.ndarray:
        """The whole pose in degrees, (J, 3)."""
        return to_degrees(self.pose)

    # --- the other fields' setters, for callbacks (assigning the field is the same) ----

    def select_joint(self, joint: int) -> None:
        self.selected_joint = joint

    def set_display_mode(self, mode: DisplayMode | str) -> None:
        self.display_mode = mode

    def set_colormap(self, name: str) -> None:
        self.colormap = name

    def set_up_axis(self, axis: str) -> None:
        self.up_axis = axis

    def set_skinning_method(self, method: str) -> None:
        self.skinning_method = method

    def set_reference_method(self, method: str) -> None:
        self.reference_method = method
