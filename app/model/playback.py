"""The clips of the open rig and where playback stands in them, free of Qt.

``Playback`` is an evented model like ``ViewerState``: the file's glTF clips and the
user's own keys, the active clip, the current time, playing, loop and speed. Every
field changes through one setter that validates it and emits its signal (none if the
value is unchanged). It drives the state: whenever the time or the active clip changes,
the active clip's pose at that time becomes the state's base pose. The wall clock that
advances the time while playing lives with the widgets (``app.timeline``).
"""

from __future__ import annotations

import math

import numpy as np
from psygnal import Signal

from app.model.state import ViewerState
from skeleton_core import Clip, KeyedClip, Pose

FPS = 30  # the frames that stepping and the frame count go by
SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0)
USER_CLIP = 0  # the user's keys are always the first clip
USER_CLIP_NAME = "keys"
USER_CLIP_MIN_LENGTH = 2.0  # seconds the user's clip spans before its keys go further
USER_CLIP_MAX_TIME = 600.0  # how far the time may go in the user's clip, to key there


class Playback:
    """Clips, the active one, and the time within it.

    ``clips[0]`` is the user's keys (a ``KeyedClip``, played as its LINEAR ``Clip``);
    the rest are the file's clips. ``start`` and ``end`` are the range the timeline
    shows and plays: a file clip's first and last key; the user's clip from 0 to its
    last key (USER_CLIP_MIN_LENGTH while that is at 0), though its time may go on to
    USER_CLIP_MAX_TIME to key further. A clip without keys drives nothing.
    """

    clips_changed = Signal()
    active_changed = Signal(int)
    time_changed = Signal(float)
    playing_changed = Signal(bool)
    loop_changed = Signal(bool)
    speed_changed = Signal(float)
    keys_changed = Signal()  # the user's keys

    def __init__(self, state: ViewerState) -> None:
        self.state = state
        self._file_clips: list[Clip] = []
        self._keys = KeyedClip.empty(USER_CLIP_NAME, 0)
        self._keys_clip: Clip | None = None  # the keys' Clip, made when first needed
        self._active = USER_CLIP
        self._time = 0.0
        self._unsampled = False  # the active clip was chosen on opening, not yet shown
        self._playing = False
        self._loop = True
        self._speed = 1.0
        state.events.rig.connect(self._on_rig_changed)

    # --- clips -------------------------------------------------------------------

    def _on_rig_changed(self) -> None:
        self.set_playing(False)
        self._file_clips = []
        self._keys = KeyedClip.empty(USER_CLIP_NAME, self.state.num_joints)
        self._keys_clip = None
        self._active, self._time, self._unsampled = USER_CLIP, 0.0, False
        self.clips_changed.emit()
        self.keys_changed.emit()
        self.active_changed.emit(self._active)
        self.time_changed.emit(self._time)

    def set_file_clips(self, clips: list[Clip]) -> None:
        """The rig's own animations (from its glTF file), after the user's clip. The
        first becomes the active clip, at its start, so Play plays the file's motion;
        it is not sampled yet (the rig stays in the pose it has, its bind pose when it
        opens) until the time moves. With none, the user's keys are active."""
        for clip in clips:
            if clip.num_joints != self.state.num_joints:
                raise ValueError(f"clip {clip.name!r} has {clip.num_joints} joints")
        self.set_playing(False)
        self._file_clips = list(clips)
        self.clips_changed.emit()
        active = USER_CLIP + 1 if self._file_clips else USER_CLIP
        time = self._file_clips[0].start if self._file_clips else 0.0
        self._unsampled = bool(self._file_clips)
        if active != self._active:
            self._active = active
            self.active_changed.emit(active)
        if time != self._time:
            self._time = time
            self.time_changed.emit(time)

    @property
    def names(self) -> list[str]:
        """What the clip selector lists."""
        count = len(self._keys)
        keys = f"My keys ({count} key{'s' if count != 1 else ''})"
        return [keys, *(clip.name for clip in self._file_clips)]

    @property
    def file_clips(self) -> list[Clip]:
        return list(self._file_clips)

    @property
    def keys(self) -> KeyedClip:
        """The user's keys; ``set_keys`` replaces them."""
        return self._keys

    def set_keys(self, keys: KeyedClip) -> None:
        if keys.rotations.shape[1] != self.state.num_joints:
            raise ValueError(f"keys of {keys.rotations.shape[1]} joints")
        if keys == self._keys:
            return
        self._keys, self._keys_clip = keys, None
        self.keys_changed.emit()
        self.clips_changed.emit()  # its name counts the keys

    def clip(self, index: int | None = None) -> Clip:
        """Clip ``index`` (the active one by default) as played."""
        index = self._active if index is None else index
        if index == USER_CLIP:
            if self._keys_clip is None:
                self._keys_clip = self._keys.to_clip(self.state.rig.skeleton)
            return self._keys_clip
        return self._file_clips[index - 1]

    @property
    def active(self) -> int:
        """The active clip's index in ``names``; assigning it is ``set_active``."""
        return self._active

    @active.setter
    def active(self, index: int) -> None:
        self.set_active(index)

    def set_active(self, index: int) -> None:
        """Play clip ``index``; the time moves into its range, and its pose is shown."""
        index = int(index)
        if not 0 <= index <= len(self._file_clips):
            raise IndexError(f"clip {index} outside 0..{len(self._file_clips)}")
        if index == self._active and not self._unsampled:
            return
        self.set_playing(False)
        self._active = index
        self.active_changed.emit(index)
        time = self.start if index != USER_CLIP else min(self._time, self.end)
        self._time = None  # always show the new clip's pose
        self.set_time(time)

    # --- range and time ----------------------------------------------------------

    @property
    def start(self) -> float:
        return 0.0 if self._active == USER_CLIP else self.clip().start

    @property
    def end(self) -> float:
        if self._active == USER_CLIP:
            last = float(self._keys.times[-1]) if len(self._keys) else 0.0
            return last if last > 0 else USER_CLIP_MIN_LENGTH
        return self.clip().end

    @property
    def duration(self) -> float:
        return self.end - self.start

    @property
    def max_time(self) -> float:
        """How far the time may go: the clip's end, or beyond for the user's keys."""
        return USER_CLIP_MAX_TIME if self._active == USER_CLIP else self.end

    @property
    def num_frames(self) -> int:
        """Frames at FPS in the range, both ends included."""
        return math.floor(self.duration * FPS + 1e-6) + 1

    @property
    def frame(self) -> int:
        """The frame the time is on (the nearest), counted from the range's start."""
        return round((self._time - self.start) * FPS)

    @property
    def time(self) -> float:
        """Seconds in the clip's own time; assigning it is ``set_time``."""
        return self._time

    @time.setter
    def time(self, seconds: float) -> None:
        self.set_time(seconds)

    def set_time(self, seconds: float) -> None:
        """Move to ``seconds`` (clamped to start..max_time) and show the clip's pose there."""
        seconds = float(seconds)
        if not math.isfinite(seconds):
            raise ValueError("the time must be finite")
        seconds = min(max(seconds, self.start), self.max_time)
        if seconds == self._time and not self._unsampled:
            return
        self._time = seconds
        self.show_sample()
        self.time_changed.emit(seconds)

    def show_sample(self) -> None:
        """Show the active clip's pose at the current time (a clip without keys shows
        nothing: the pose on screen stays)."""
        if self.state.rig is None:
            return
        self._unsampled = False
        clip = self.clip()
        if clip.tracks:
            self.state.set_base_pose(clip.sample(self._time), clip.sample_morph_weights(self._time))

    def step(self, frames: int) -> None:
        """Pause and move ``frames`` frames (at FPS) from the frame the time is on."""
        self.set_playing(False)
        self.set_time(self.start + (self.frame + frames) / FPS)

    # --- playing -----------------------------------------------------------------

    @property
    def playing(self) -> bool:
        return self._playing

    @playing.setter
    def playing(self, value: bool) -> None:
        self.set_playing(value)

    def set_playing(self, value: bool) -> None:
        """Start or stop playing. Playing a clip whose time is at its end, not looping,
        starts it over. A clip without keys, or of no length, does not play."""
        value = bool(value)
        if value and (self.state.rig is None or not self.clip().tracks or self.duration <= 0):
            value = False
        if value == self._playing:
            return
        if value and self._time >= self.end:
            self.set_time(self.start)
        self._playing = value
        self.playing_changed.emit(value)

    def toggle_playing(self) -> None:
        self.set_playing(not self._playing)

    def advance_to(self, seconds: float) -> None:
        """Where the wall clock says playback is: wrap around when looping, else stop at
        the end."""
        start, end = self.start, self.end
        if seconds >= end:
            if self._loop and end > start:
                seconds = start + (seconds - start) % (end - start)
            else:
                self.set_time(end)
                self.set_playing(False)
                return
        self.set_time(seconds)

    @property
    def loop(self) -> bool:
        return self._loop

    @loop.setter
    def loop(self, value: bool) -> None:
        self.set_loop(value)

    def set_loop(self, value: bool) -> None:
        value = bool(value)
        if value != self._loop:
            self._loop = value
            self.loop_changed.emit(value)

    @property
    def speed(self) -> float:
        """Playback speed, one of SPEEDS; assigning it is ``set_speed``."""
        return self._speed

    @speed.setter
    def speed(self, value: float) -> None:
        self.set_speed(value)

    def set_speed(self, value: float) -> None:
        value = float(value)
        if value not in SPEEDS:
            raise ValueError(f"speed {value:g} is not one of {', '.join(f'{s:g}' for s in SPEEDS)}")
        if value != self._speed:
            self._speed = value
            self.speed_changed.emit(value)

    # --- keys --------------------------------------------------------------------

    def key_pose(self) -> Pose:
        """The pose on screen as a Pose to key (rotations and, for a sampled pose,
        translations; keys do not hold scales)."""
        shown = self.state.shown_pose()
        if isinstance(shown, Pose):
            return Pose(shown.rotations, shown.translations)
        return self.state.rig.skeleton.pose_from_euler(np.asarray(shown))

    def keys_with(self, time: float, pose: Pose) -> KeyedClip:
        """The user's keys with ``pose`` keyed at ``time``. Keys carry translations all or
        none: a key with translations gives the others their rest ones, and the reverse."""
        keys = self._keys
        offsets = self.state.rig.skeleton.offsets
        if len(keys) and (keys.translations is None) != (pose.translations is None):
            if keys.translations is None:
                moved = np.broadcast_to(offsets, (len(keys), *offsets.shape))
                keys = KeyedClip(keys.name, keys.times, keys.rotations, moved)
            else:
                pose = Pose(pose.rotations, offsets)
        return keys.set_key(time, pose)
