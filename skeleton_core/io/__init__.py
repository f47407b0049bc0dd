"""File formats: the 6.837 rig files (.skel, .obj, .attach), glTF 2.0, FBX, USD, and pose
files."""

from .animation_files import (
    ANIMATION_LOADERS,
    holds_animations,
    load_animations,
    load_skeleton_and_clips,
)
from .attach_format import read_attach, write_attach
from .clip_file import read_clip, write_clip
from .gltf_export import write_glb
from .gltf_format import GLTF_SUFFIXES, GltfSkin, gltf_skins, is_gltf, read_gltf
from .obj_format import read_obj, write_obj
from .pose_file import read_pose, write_pose
from .rig_files import RIG_SUFFIXES, load_rig, rig_paths
from .skel_format import read_skel, write_skel
from .usd_animation import read_usd_animations
from .usd_export import USD_EXPORT_SUFFIXES, write_usd
from .usd_format import USD_SUFFIXES, is_usd, read_usd

__all__ = [
    "ANIMATION_LOADERS",
    "GLTF_SUFFIXES",
    "RIG_SUFFIXES",
    "USD_EXPORT_SUFFIXES",
    "USD_SUFFIXES",
    "GltfSkin",
    "gltf_skins",
    "holds_animations",
    "is_gltf",
    "is_usd",
    "load_animations",
    "load_rig",
    "load_skeleton_and_clips",
    "read_attach",
    "read_clip",
    "read_gltf",
    "read_obj",
    "read_pose",
    "read_skel",
    "read_usd",
    "read_usd_animations",
    "rig_paths",
    "write_attach",
    "write_clip",
    "write_glb",
    "write_obj",
    "write_pose",
    "write_skel",
    "write_usd",
]
