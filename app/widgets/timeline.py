"""The timeline: clip selector, transport, scrub slider with the user's keys, and the
wall clock that plays.

``Timeline`` observes the ``Playback`` model and edits it; ``PlaybackClock`` advances
its time while it plays. The clock follows the wall (``now``, the monotonic clock unless
one is given): each tick samples the clip at the elapsed time times the speed, so when
drawing cannot keep up, frames are dropped, never queued, and a 2 s clip takes 2 s by
that clock whatever the frame rate.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from PySide6 import QtCore, QtGui, QtWidgets

from app.model.playback import FPS, SPEEDS, Playback

TICK_MS = 2  # how often the clock looks at the wall while playing
# A sample not yet on screen is not replaced by a newer one for this long: sampling
# again before the frame is drawn would be skinning no one sees.
PENDING_FRAME_MS = 100
FPS_WINDOW_MS = 500  # the achieved frame rate is measured over this long
# While playing, the time box, slider and frame label repaint at most this often: no one
# reads them faster, and repainting them every frame costs the viewport a tenth of its rate.
PLAYING_REFRESH_MS = 50
SLIDER_STEPS_PER_SECOND = 1000  # the slider counts milliseconds
KEY_COLOR = QtGui.QColor(255, 160, 40)


class PlaybackClock(QtCore.QObject):
    """Plays ``playback`` on the wall clock while ``playback.playing``.

    ``frames_drawn`` counts the frames the viewport has drawn; the clock reports the
    rate achieved through ``fps_changed`` while playing (0 when stopped). ``now`` is
    the clock read, in seconds (monotonic); every duration here is measured on it, so
    a test can play by a clock of its own.
    """

    fps_changed = QtCore.Signal(float)

    def __init__(
        self,
        playback: Playback,
        frames_drawn: Callable[[], int],
        parent: QtCore.QObject | None = None,
        now: Callable[[], float] = time.monotonic,
    ) -> None:
        super().__init__(parent)
        self.playback = playback
        self.frames_drawn = frames_drawn
        self.now = now
        self.ticks = 0  # timer ticks while playing, for tests
        self._timer = QtCore.QTimer(self)
        self._timer.setTimerType(QtCore.Qt.TimerType.PreciseTimer)
        self._timer.setInterval(TICK_MS)
        self._timer.timeout.connect(self.tick)
        self._started = 0.0  # ``now`` when the clip time was last anchored
        self._anchor = 0.0  # the clip time then
        self._advancing = False
        self._fps_since = 0.0
        self._fps_frames = 0
        self._pending: int | None = None  # frames drawn when the last sample asked for one
        self._sampled_at = 0.0
        playback.playing_changed.connect(self._on_playing)
        playback.time_changed.connect(self._on_time)
        playback.speed_changed.connect(self._rebase)

    def _on_playing(self, playing: bool) -> None:
        if playing:
            self._rebase()
            self._fps_since = self._started
            self._fps_frames = self.frames_drawn()
            self._pending = None
            self._timer.start()
        else:
            self._timer.stop()
            self.fps_changed.emit(0.0)

    def _rebase(self, *_) -> None:
        """Count the wall from now, at the current clip time (after a seek or a speed
        change)."""
        self._anchor = self.playback.time
        self._started = self.now()

    def frame_drawn(self) -> None:
        """A frame is on screen: while playing, sample the next one as soon as the event
        loop is free, rather than at the next tick."""
        if self.playback.playing:
            QtCore.QTimer.singleShot(0, self.tick)

    def _on_time(self, _time: float) -> None:
        if not self._advancing and self.playback.playing:
            self._rebase()  # the user moved the time while playing: go on from there

    def tick(self) -> None:
        """Look at the clock (every TICK_MS, and once a frame is drawn): sample the clip
        where the clock says playback is, unless the last sample still waits to be drawn
        (for at most PENDING_FRAME_MS)."""
        playback = self.playback
        if not playback.playing:
            self._timer.stop()
            return
        self.ticks += 1
        now = self.now()
        drawn = self.frames_drawn()
        if drawn == self._pending and now - self._sampled_at < PENDING_FRAME_MS / 1000:
            return  # the last sample is not on screen yet
        seconds = self._anchor + (now - self._started) * playback.speed
        self._advancing = True
        try:
            before = playback.time
            playback.advance_to(seconds)
            self._pending = drawn if playback.time != before else None
            self._sampled_at = now
            if playback.playing and playback.time < before:  # wrapped around: count anew
                self._anchor, self._started = playback.time, now
        finally:
            self._advancing = False
        waited = now - self._fps_since
        if waited >= FPS_WINDOW_MS / 1000:
            drawn = self.frames_drawn()
            self.fps_changed.emit((drawn - self._fps_frames) / waited)
            self._fps_frames, self._fps_since = drawn, now


class KeySlider(QtWidgets.QSlider):
    """The scrub slider, in milliseconds, with a tick under it at each of the user's keys."""

    def __init__(self, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(QtCore.Qt.Orientation.Horizontal, parent)
        self.key_values: list[int] = []  # slider values of the keys shown
        self.setMinimumHeight(26)

    def set_keys(self, values: list[int]) -> None:
        if values != self.key_values:
            self.key_values = values
            self.update()

    def paintEvent(self, event: QtGui.QPaintEvent) -> None:
        super().paintEvent(event)
        if not self.key_values:
            return
        option = QtWidgets.QStyleOptionSlider()
        self.initStyleOption(option)
        style = self.style()
        groove = style.subControlRect(
            QtWidgets.QStyle.ComplexControl.CC_Slider,
            option,
            QtWidgets.QStyle.SubControl.SC_SliderGroove,
            self,
        )
        handle = style.subControlRect(
            QtWidgets.QStyle.ComplexControl.CC_Slider,
            option,
            QtWidgets.QStyle.SubControl.SC_SliderHandle,
            self,
        )
        span = groove.width() - handle.width()
        painter = QtGui.QPainter(self)
        painter.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing)
        painter.setPen(QtCore.Qt.PenStyle.NoPen)
        painter.setBrush(KEY_COLOR)
        bottom = self.height() - 1
        for value in self.key_values:
            if not self.minimum() <= value <= self.maximum():
                continue
            x = (
                groove.x()
                + handle.width() / 2
                + QtWidgets.QStyle.sliderPositionFromValue(
                    self.minimum(), self.maximum(), value, span
                )
            )
            painter.drawPolygon(
                QtGui.QPolygonF(
                    [
                        QtCore.QPointF(x, bottom - 6),
                        QtCore.QPointF(x - 4, bottom),
                        QtCore.QPointF(x + 4, bottom),
                    ]
                )
            )
        painter.end()


class Timeline(QtWidgets.QWidget):
    """Clip selector, play / pause, frame steps, time, frame count, loop, speed, the
    achieved frame rate, and the scrub slider with the user's keys."""

    def __init__(
        self, playback: Playback, clock: PlaybackClock, parent: QtWidgets.QWidget | None = None
    ) -> None:
        super().__init__(parent)
        self.playback = playback
        self._shown = QtCore.QElapsedTimer()  # since the time was last shown
        self._refresh = QtCore.QTimer(self)
        self._refresh.setSingleShot(True)
        self._build_controls()
        self._build_layout()
        self._connect_signals(clock)
        self._show_clips()
        self._show_loop(playback.loop)
        self._show_speed(playback.speed)
        self._show_playing(playback.playing)

    def _build_controls(self) -> None:
        self.clip_selector = QtWidgets.QComboBox()
        self.clip_selector.setObjectName("clipSelector")
        self.clip_selector.setSizeAdjustPolicy(
            QtWidgets.QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon
        )
        self.clip_selector.setMinimumContentsLength(8)
        self.clip_selector.setToolTip("The clip played: your keys, or the file's animations")
        style = self.style()
        pixmap = QtWidgets.QStyle.StandardPixmap
        self.back_button = self._button(pixmap.SP_MediaSeekBackward, "One frame back (,)")
        self.play_button = self._button(pixmap.SP_MediaPlay, "Play / pause (Space)")
        self.play_button.setObjectName("playButton")
        self.forward_button = self._button(pixmap.SP_MediaSeekForward, "One frame forward (.)")
        self._play_icon = style.standardIcon(pixmap.SP_MediaPlay)
        self._pause_icon = style.standardIcon(pixmap.SP_MediaPause)
        self.time_box = QtWidgets.QDoubleSpinBox()
        self.time_box.setObjectName("timeBox")
        self.time_box.setDecimals(3)
        self.time_box.setSingleStep(1.0 / FPS)
        self.time_box.setSuffix(" s")
        self.time_box.setKeyboardTracking(False)
        self.time_box.setToolTip("The current time, in the clip's seconds")
        self.frame_label = QtWidgets.QLabel()
        self.frame_label.setObjectName("frameLabel")
        self.loop_box = QtWidgets.QCheckBox("Loop")
        self.loop_box.setObjectName("loopBox")
        self.loop_box.setFocusPolicy(QtCore.Qt.FocusPolicy.NoFocus)
        self.speed_box = QtWidgets.QComboBox()
        self.speed_box.setObjectName("speedBox")
        self.speed_box.setFocusPolicy(QtCore.Qt.FocusPolicy.NoFocus)
        self.speed_box.setToolTip("Playback speed")
        for speed in SPEEDS:
            self.speed_box.addItem(f"{speed:g}×", speed)
        self.fps_label = QtWidgets.QLabel()
        self.fps_label.setObjectName("fpsLabel")
        self.fps_label.setMinimumWidth(self.fontMetrics().horizontalAdvance("00.0 fps"))
        self.fps_label.setToolTip("Frames drawn per second while playing")
        self.slider = KeySlider()
        self.slider.setObjectName("timeSlider")
        self.slider.setFocusPolicy(QtCore.Qt.FocusPolicy.NoFocus)
        self.slider.setToolTip("Scrub; the marks are your keys")

    def _build_layout(self) -> None:
        """The transport row over the scrubbing slider."""
        row = QtWidgets.QHBoxLayout()
        row.setContentsMargins(0, 0, 0, 0)
        row.addWidget(self.clip_selector)
        row.addWidget(self.back_button)
        row.addWidget(self.play_button)
        row.addWidget(self.forward_button)
        row.addWidget(self.time_box)
        row.addWidget(self.frame_label)
        row.addStretch(1)
        row.addWidget(self.loop_box)
        row.addWidget(self.speed_box)
        scrub = QtWidgets.QHBoxLayout()
        scrub.setContentsMargins(0, 0, 0, 0)
        scrub.addWidget(self.slider, stretch=1)
        scrub.addWidget(self.fps_label)
        layout = QtWidgets.QVBoxLayout(self)
        layout.setContentsMargins(4, 2, 4, 2)
        layout.setSpacing(2)
        layout.addLayout(row)
        layout.addLayout(scrub)

    def _connect_signals(self, clock: PlaybackClock) -> None:
        playback = self.playback
        self.clip_selector.activated.connect(playback.set_active)
        self.back_button.clicked.connect(lambda: playback.step(-1))
        self.forward_button.clicked.connect(lambda: playback.step(1))
        self.play_button.clicked.connect(lambda: playback.toggle_playing())
        self.time_box.valueChanged.connect(playback.set_time)
        self.slider.valueChanged.connect(self._on_slider)
        self.loop_box.toggled.connect(playback.set_loop)
        self.speed_box.currentIndexChanged.connect(
            lambda i: playback.set_speed(self.speed_box.itemData(i))
        )
        playback.clips_changed.connect(self._show_clips)
        playback.active_changed.connect(self._show_range)
        playback.keys_changed.connect(self._show_range)
        playback.time_changed.connect(self._show_time)
        playback.playing_changed.connect(self._show_playing)
        playback.loop_changed.connect(self._show_loop)
        playback.speed_changed.connect(self._show_speed)
        clock.fps_changed.connect(self._show_fps)
        self._refresh.timeout.connect(lambda: self._show_time(self.playback.time))

    def _button(self, icon, tip: str) -> QtWidgets.QToolButton:
        button = QtWidgets.QToolButton()
        button.setIcon(self.style().standardIcon(icon))
        button.setToolTip(tip)
        button.setAutoRaise(True)
        button.setFocusPolicy(QtCore.Qt.FocusPolicy.NoFocus)
        return button

    # --- the model, shown ----------------------------------------------------------

    def _show_clips(self) -> None:
        selector = self.clip_selector
        selector.blockSignals(True)
        selector.clear()
        selector.addItems(self.playback.names)
        selector.setCurrentIndex(self.playback.active)
        selector.blockSignals(False)
        self._show_range()

    def _show_range(self, *_) -> None:
        playback = self.playback
        self.clip_selector.setCurrentIndex(playback.active)
        enabled = playback.state.rig is not None
        self.setEnabled(enabled)
        self.time_box.blockSignals(True)
        self.slider.blockSignals(True)
        self.time_box.setRange(playback.start, playback.max_time)
        self.slider.setRange(
            round(playback.start * SLIDER_STEPS_PER_SECOND),
            round(playback.end * SLIDER_STEPS_PER_SECOND),
        )
        self.slider.setPageStep(max(1, round(SLIDER_STEPS_PER_SECOND / 10)))
        self.slider.setSingleStep(max(1, round(SLIDER_STEPS_PER_SECOND / FPS)))
        self.time_box.blockSignals(False)
        self.slider.blockSignals(False)
        self.slider.set_keys([round(t * SLIDER_STEPS_PER_SECOND) for t in playback.keys.times])
        self.play_button.setEnabled(enabled and bool(playback.clip().tracks))
        self._show_time(playback.time)

    def _show_time(self, seconds: float) -> None:
        playback = self.playback
        if playback.playing and self._shown.isValid():
            wait = PLAYING_REFRESH_MS - self._shown.elapsed()
            if wait > 0:
                if not self._refresh.isActive():
                    self._refresh.start(wait)
                return
        self._refresh.stop()
        self._shown.start()
        if round(self.time_box.value(), 3) != round(seconds, 3):
            self.time_box.blockSignals(True)
            self.time_box.setValue(seconds)
            self.time_box.blockSignals(False)
        self.slider.blockSignals(True)
        self.slider.setValue(round(seconds * SLIDER_STEPS_PER_SECOND))
        self.slider.blockSignals(False)
        self.frame_label.setText(f"frame {playback.frame} / {playback.num_frames - 1}")

    def _on_slider(self, value: int) -> None:
        self.playback.set_time(value / SLIDER_STEPS_PER_SECOND)

    def _show_playing(self, playing: bool) -> None:
        self.play_button.setIcon(self._pause_icon if playing else self._play_icon)
        self.play_button.setChecked(playing)
        if not playing:
            self._show_time(self.playback.time)  # where it stopped, at once

    def _show_loop(self, loop: bool) -> None:
        self.loop_box.setChecked(loop)

    def _show_speed(self, speed: float) -> None:
        self.speed_box.setCurrentIndex(self.speed_box.findData(speed))

    def _show_fps(self, fps: float) -> None:
        self.fps_label.setText(f"{fps:.1f} fps" if fps > 0 else "")
