"""The weight brush's settings, free of Qt and VTK, evented as ``ViewerState`` is:
assigning ``settings.radius_px`` emits ``settings.events.radius_px(new, old)``."""

from __future__ import annotations

from dataclasses import dataclass

from psygnal import evented

from skeleton_core.weights.paint import FALLOFFS, MODES

# The radius slider's range, in screen pixels, and the strength's steps.
RADIUS_RANGE_PX = (2, 400)


@evented
@dataclass
class PaintSettings:
    """What the brush does. ``active``: paint mode is on (left drag paints).
    ``mode`` in MODES, ``falloff`` in FALLOFFS; ``radius_px`` in screen pixels (made
    world at each stroke's start); ``strength`` in [0, 1]; ``mirror``: paint across x
    too; ``locked``: the joints whose weights the brush never changes (sorted)."""

    active: bool = False
    mode: str = "add"
    falloff: str = "smooth"
    radius_px: int = 40
    strength: float = 0.5
    mirror: bool = False
    locked: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if self.mode not in MODES or self.falloff not in FALLOFFS:
            raise ValueError(f"mode in {MODES} and falloff in {FALLOFFS}")

    def toggle_lock(self, joint: int) -> None:
        """Lock ``joint`` if unlocked, else unlock it."""
        locked = set(self.locked) ^ {int(joint)}
        self.locked = tuple(sorted(locked))

    def stroke_mode(self, reverse: bool, smooth: bool) -> str:
        """The mode of a stroke: Shift smooths, Ctrl turns add and subtract round."""
        if smooth:
            return "smooth"
        if reverse and self.mode in ("add", "subtract"):
            return "subtract" if self.mode == "add" else "add"
        return self.mode
