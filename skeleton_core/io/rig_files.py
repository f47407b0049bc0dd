"""Finding and loading rigs: a 6.837 rig's three files (.skel, .obj, .attach), glTF, FBX
or USD."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from ..errors import RigFormatError
from ..model.rig import Rig
from . import fbx_format, gltf_format, usd_format
from .attach_format import read_attach
from .files import UnreadableFile, referenced_error
from .obj_format import read_obj
from .skel_format import read_skel

RIG_SUFFIXES = (".skel", ".obj", ".attach")
NEEDS = "a 6.837 rig is a .skel, an .obj and an .attach side by side"


def rig_paths(path: str | os.PathLike) -> tuple[Path, Path, Path]:
    """The .skel, .obj and .attach paths for a base path, one of the three files, or a folder
    holding exactly one .skel."""
    path = Path(path)
    if path.is_dir():
        skels = sorted(path.glob("*.skel"))
        if len(skels) != 1:
            found = "no .skel file" if not skels else f"{len(skels)} .skel files"
            raise RigFormatError(path, None, f"the folder holds {found}; open one of its files")
        path = skels[0]
    base = path.with_suffix("") if path.suffix.lower() in RIG_SUFFIXES else path
    skel, obj, attach = (_sibling(base, suffix) for suffix in RIG_SUFFIXES)
    return skel, obj, attach


def _sibling(base: Path, suffix: str) -> Path:
    """``base`` + ``suffix``, or the one file beside it that matches ignoring case
    (``Model1.OBJ``): rigs come from systems where case does not matter."""
    exact = Path(f"{base}{suffix}")
    if exact.is_file() or not base.parent.is_dir():
        return exact
    wanted = exact.name.lower()
    matches = [p for p in base.parent.iterdir() if p.name.lower() == wanted and p.is_file()]
    return matches[0] if len(matches) == 1 else exact


def load_rig(path: str | os.PathLike, skin: int | None = None) -> Rig:
    """Load a rig: a .gltf or .glb file (``skin`` picks one of several; by default the
    one with the most skinned vertices), or a 6.837 rig by its base path
    (``path/Model1``), any one of its three files, or a folder with one rig.

    Raises RigFormatError naming the file and the line or JSON location at fault. A
    file that cannot be read at all is named after the one ``path`` names, when it is
    not that one (a glTF buffer, a 6.837 rig's sibling): ``Model1.obj: cannot read
    Model1.attach (no such file)``.
    """
    name = os.fspath(path).lower()
    loader = next((f for s, f in RIG_LOADERS.items() if name.endswith(s)), read_6837_rig)
    return loader(path, skin)


def read_6837_rig(path: str | os.PathLike, skin: int | None = None) -> Rig:
    """A 6.837 rig by its base path, any one of its three files, or a folder with one
    rig (see ``load_rig``); ``skin`` can only be 0."""
    if skin not in (None, 0):
        raise RigFormatError(path, None, f"a 6.837 rig has one skin, not skin {skin}")
    paths = rig_paths(path)
    named = Path(path)
    for sibling in sorted(paths, key=lambda p: p != named):  # the file named first
        if not sibling.is_file():
            cause = "a folder, not a file" if sibling.is_dir() else "no such file"
            if sibling == named:
                raise UnreadableFile(path, cause)
            raise referenced_error(path, None, sibling.name, f"{cause}; {NEEDS}")
    skel_path, obj_path, attach_path = paths
    try:
        skeleton = read_skel(skel_path)
        mesh = read_obj(obj_path)
        weights = read_attach(attach_path, skeleton.num_joints, mesh.num_vertices)
    except UnreadableFile as error:  # there, but not readable (permissions)
        if Path(error.path) == named:
            raise
        raise referenced_error(path, None, Path(error.path).name, error.cause) from None
    try:
        return Rig(skeleton, mesh, weights, name=skel_path.stem)
    except ValueError as error:  # values the float32 kernels cannot hold
        where = obj_path if "vertex" in str(error) else attach_path
        raise RigFormatError(where, None, str(error)) from None


RigLoader = Callable[[str | os.PathLike, int | None], Rig]
# Suffix (lower case) -> loader, merged from the entries each format module declares,
# as trimesh's exchange/load.py does: another format is one more entry. A path with
# none of them (a base path, a folder) is a 6.837 rig's.
RIG_LOADERS: dict[str, RigLoader] = {
    **dict.fromkeys(RIG_SUFFIXES, read_6837_rig),
    **gltf_format.RIG_LOADERS,
    **fbx_format.RIG_LOADERS,
    **usd_format.RIG_LOADERS,
}
