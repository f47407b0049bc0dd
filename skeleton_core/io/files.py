"""Reading files into RigFormatError-friendly bytes, and atomic writes."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from ..errors import RigFormatError


def read_bytes(path: str | os.PathLike) -> bytes:
    """The file's bytes; any OS error becomes a whole-file RigFormatError."""
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as error:
        raise RigFormatError(path, None, f"cannot read file: {error.strerror or error}") from None


def read_json_object(path: str | os.PathLike, kind: str) -> dict:
    """The JSON object in ``path`` (a ``kind`` file, for messages). NaN and Infinity
    literals are refused; any problem is a RigFormatError naming the file (and line)."""
    try:
        document = json.loads(read_bytes(path).decode("utf-8-sig"), parse_constant=_refuse)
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


def shown(token: bytes) -> str:
    """A token as it appears in error messages."""
    return repr(token.decode("utf-8", errors="replace"))
