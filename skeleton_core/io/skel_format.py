"""The 6.837 .skel format: one joint per line, ``x y z parent``.

``#`` or ``//`` starts a comment; a comment after the four fields names the joint.
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import RigFormatError
from ..model.skeleton import Skeleton, SkeletonError
from .files import atomic_write_text, finite_float, read_bytes


def _split_comment(line: str) -> tuple[str, str | None]:
    cuts = [i for i in (line.find("#"), line.find("//")) if i >= 0]
    if not cuts:
        return line, None
    cut = min(cuts)
    marker = 2 if line.startswith("//", cut) else 1
    return line[:cut], line[cut + marker :].strip()


def read_skel(path: str | os.PathLike) -> Skeleton:
    """Read a .skel file. Raises RigFormatError with the file and line."""
    data = read_bytes(path)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        raise RigFormatError(path, line, "not UTF-8 text") from None

    offsets: list[tuple[float, float, float]] = []
    parents: list[int] = []
    names: list[str] = []
    line_of_joint: list[int] = []
    # split("\n"), not splitlines(): line numbers must match what editors show.
    for lineno, line in enumerate(text.split("\n"), start=1):
        fields_text, comment = _split_comment(line)
        fields = fields_text.split()
        if not fields:
            continue
        if len(fields) != 4:
            raise RigFormatError(
                path, lineno, f"expected 4 fields 'x y z parent', got {len(fields)}"
            )
        offset = []
        for axis, token in zip("xyz", fields[:3], strict=True):
            offset.append(finite_float(token, f"{axis} offset {token!r}", path, lineno))
        try:
            parent = int(fields[3])
        except ValueError:
            raise RigFormatError(
                path, lineno, f"parent index {fields[3]!r} is not an integer"
            ) from None
        offsets.append((offset[0], offset[1], offset[2]))
        parents.append(parent)
        names.append(comment or f"joint {len(names)}")
        line_of_joint.append(lineno)

    if not offsets:
        raise RigFormatError(path, None, "no joints: the file is empty")
    try:
        return Skeleton(np.array(offsets), np.array(parents), names)
    except SkeletonError as error:
        line = line_of_joint[error.joint] if error.joint is not None else None
        raise RigFormatError(path, line, str(error)) from None


def write_skel(path: str | os.PathLike, skeleton: Skeleton) -> None:
    """Write ``skeleton`` as .skel, each joint's name as a trailing comment."""
    lines = []
    for (x, y, z), parent, name in zip(
        skeleton.offsets.tolist(), skeleton.parents.tolist(), skeleton.names, strict=True
    ):
        if "\n" in name or "\r" in name:
            raise ValueError(f"joint name {name!r} spans lines")
        if not name or name != name.strip():
            # read_skel strips the comment and names an empty one 'joint <index>'.
            raise ValueError(f"joint name {name!r} would not read back the same")
        lines.append(f"{x!r} {y!r} {z!r} {parent} # {name}\n")
    atomic_write_text(path, "".join(lines))
