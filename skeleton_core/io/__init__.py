"""File formats: the 6.837 rig files (.skel, .obj, .attach) and Rigscope pose files."""

from .attach_format import read_attach, write_attach
from .obj_format import read_obj, write_obj
from .pose_file import read_pose, write_pose
from .rig_files import RIG_SUFFIXES, load_rig, rig_paths
from .skel_format import read_skel, write_skel

__all__ = [
    "RIG_SUFFIXES",
    "load_rig",
    "read_attach",
    "read_obj",
    "read_pose",
    "read_skel",
    "rig_paths",
    "write_attach",
    "write_obj",
    "write_pose",
    "write_skel",
]
