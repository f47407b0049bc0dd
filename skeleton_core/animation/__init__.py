"""Animation: clips of keyframe tracks, sampled as glTF defines."""

from .clip import INTERPOLATIONS, PATHS, Clip, Poses, Track, slerp
from .keys import KeyedClip

__all__ = ["INTERPOLATIONS", "PATHS", "Clip", "KeyedClip", "Poses", "Track", "slerp"]
