"""Animation: clips of keyframe tracks, sampled as glTF defines."""

from .clip import INTERPOLATIONS, PATHS, Clip, Poses, Track, slerp

__all__ = ["INTERPOLATIONS", "PATHS", "Clip", "Poses", "Track", "slerp"]
