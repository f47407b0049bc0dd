"""Reading files into RigFormatError-friendly bytes, and atomic writes."""

from __future__ import annotations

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
