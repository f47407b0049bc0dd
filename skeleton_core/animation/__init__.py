"""Animation: clips of keyframe tracks, sampled as glTF defines."""

from .clip import INTERPOLATIONS, PATHS, Clip, MorphTrack, Poses, Track, slerp
from .keys import KeyedClip
from .retarget import MatchReport, match_joints, retarget

__all__ = [
    "INTERPOLATIONS",
    "PATHS",
    "Clip",
    "KeyedClip",
    "MatchReport",
    "MorphTrack",
    "Poses",
    "Track",
    "match_joints",
    "retarget",
    "slerp",
]
