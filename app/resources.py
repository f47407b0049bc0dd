"""Paths of the bundled resources."""

from __future__ import annotations

from pathlib import Path

RESOURCES = Path(__file__).resolve().parent.parent / "resources"
SAMPLE_RIG = RESOURCES / "sample"  # base path: sample.skel, sample.obj, sample.attach
ICON = RESOURCES / "icons" / "rigscope.svg"
