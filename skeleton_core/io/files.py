"""Reading files into RigFormatError-friendly bytes, and atomic writes."""

from __future__ import annotations

import errno
import json
import math
import os
import tempfile
from pathlib import Path

from ..errors import RigFormatError

# Why a file could not be read, in the words a message ends with: "(no such file)".
_CAUSES = {
    errno.ENOENT: "no such file",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.EISDIR: "a folder, not a file",
    errno.ENOTDIR: "a file stands where a folder should",
    errno.ELOOP: "a loop of symbolic links",
}
MAX_SHOWN_NAME = 80  # characters of a referenced file's name in a message


class UnreadableFile(RigFormatError):
    """A file the OS would not read; ``cause`` says why ("no such file")."""

    def __init__(self, path: str | os.PathLike, cause: str) -> None:
        super().__init__(path, None, f"cannot read file ({cause})")
        self.cause = cause

    def __reduce__(self):
        return (type(self), (self.path, self.cause))


def os_cause(error: OSError) -> str:
    """An OSError's cause, short and lower-case: "no such file", "permission denied"."""
    cause = _CAUSES.get(error.errno)
    if cause is None:
        text = error.strerror or str(error) or type(error).__name__
        cause = text[:1].lower() + text[1:]
    return cause


def read_bytes(path: str | os.PathLike, limit: int | None = None) -> bytes:
    """The file's bytes (at most ``limit`` of them, if given); any OS error becomes an
    UnreadableFile, a whole-file RigFormatError: ``Model1.obj: cannot read file (no
    such file)``."""
    try:
        with open(path, "rb") as f:
            return f.read() if limit is None else f.read(max(limit, 0))
    except OSError as error:
        raise UnreadableFile(path, os_cause(error)) from None


def shown_name(name: str) -> str:
    """A file name as a message shows it, cut to MAX_SHOWN_NAME characters."""
    return name if len(name) <= MAX_SHOWN_NAME else name[: MAX_SHOWN_NAME - 3] + "..."


def referenced_error(
    opened: str | os.PathLike, where: str | None, name: str, cause: str
) -> RigFormatError:
    """The error for a file the user did not name but ``opened`` refers to (a glTF
    buffer's URI, a 6.837 rig's sibling): the file opened, the place in it (a JSON
    location, or None), then the cause:
    ``Model.gltf: buffers[0]: cannot read nothing-here.bin (no such file)``."""
    reason = f"cannot read {shown_name(name)} ({cause})"
    return RigFormatError(opened, None, f"{where}: {reason}" if where else reason)


def read_referenced(
    path: str | os.PathLike,
    opened: str | os.PathLike,
    where: str | None,
    name: str,
    limit: int | None = None,
) -> bytes:
    """The bytes of ``path`` (at most ``limit``), a file ``opened`` refers to as
    ``name`` at ``where``; an OS error is ``referenced_error``'s RigFormatError."""
    try:
        return read_bytes(path, limit)
    except UnreadableFile as error:
        raise referenced_error(opened, where, name, error.cause) from None


def read_json_object(path: str | os.PathLike, kind: str) -> dict:
    """The JSON object in ``path`` (a ``kind`` file, for messages). NaN and Infinity
    literals are refused; any problem is a RigFormatError naming the file (and line)."""
    data = read_bytes(path)  # its RigFormatError is a ValueError: not caught below
    try:
        document = json.loads(data.decode("utf-8-sig"), parse_constant=_refuse)
    except UnicodeDecodeError:
        raise RigFormatError(path, None, "not UTF-8 text") from None
    except json.JSONDecodeError as error:
        raise RigFormatError(path, error.lineno, f"not valid JSON: {error.msg}") from None
    except ValueError as error:  # NaN / Infinity literals
        raise RigFormatError(path, None, str(error)) from None
    if not isinstance(document, dict):
        raise RigFormatError(path, None, f"a {kind} file must be a JSON object")
    return document


def _refuse(name: str):
    raise ValueError(f"{name} is not a valid number")


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8, newlines as given) atomically: see ``atomic_write_bytes``."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to a temporary file beside ``path``, fsync it, then rename it over
    ``path``.

    A failure at any point leaves an existing file at ``path`` untouched, and no
    temporary file behind.
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def finite_float(token: str | bytes, label: str, path: str | os.PathLike, lineno: int) -> float:
    """``token`` as a finite float; else RigFormatError at ``path``:``lineno``, "<label>
    is not a number" or "<label> is not finite"."""
    try:
        value = float(token)
    except ValueError:
        raise RigFormatError(path, lineno, f"{label} is not a number") from None
    if not math.isfinite(value):
        raise RigFormatError(path, lineno, f"{label} is not finite")
    return value


def shown(token: bytes) -> str:
    """A token as it appears in error messages."""
    return repr(token.decode("utf-8", errors="replace"))
