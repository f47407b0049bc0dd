"""ufbx in a child process: the FBX readers' values cross back as numpy arrays.

ufbx 0.0.5's Python bindings read freed memory when a wrapper of a scene's element is
dropped, whether before or after the scene is freed (glibc's ``MALLOC_PERTURB_``
turns that into a crash every time; without it, a heap quietly corrupted, which
crashed later, once in a pure-Python line). So the scenes and every wrapper live in a
child interpreter, which frees nothing and leaves with ``os._exit``; a crash, a hang
or a runaway allocation there is a RigFormatError here, and the app's process never
holds a ufbx object. One child answers request after request (its start costs ten
times a small file's read) until it has read ``MAX_LOADS`` files; a child that dies
after reading others is replaced and the file tried once more.

``read_scene(path, copy, *args)`` runs ``copy(scene, keep, *args)`` in the child.
``copy`` is a module-level ``_copy*`` function of ``skeleton_core.io.fbx_*``; its
arguments are JSON values (dicts with int keys included). It returns dataclasses of
this package's FBX modules, lists, tuples, dicts, strings, numbers and numpy arrays,
which travel as raw bytes under a JSON header (no pickle) and are rebuilt here.
"""

from __future__ import annotations

import atexit
import dataclasses
import importlib
import json
import os
import select
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import RigFormatError

# Wall time of one read and address space the child may take (a 100 MB character needs
# ~2 GB); files one child reads before a fresh one takes over (it frees nothing).
TIMEOUT_SECONDS = 300.0
MEMORY_BYTES = 8 << 30
MAX_LOADS = 32
_PACKAGE_ROOT = Path(__file__).resolve().parents[2]
_KEPT: list[list] = []  # the child's ufbx objects, alive until it ends


def read_scene(path: str | os.PathLike, copy: Callable[..., Any], *args: Any) -> Any:
    """``copy(scene, keep, *args)`` of the ufbx scene of ``path``, run in the child
    process (see the module's notes). Raises RigFormatError naming the file."""
    if not (
        copy.__module__.startswith(f"{__package__}.fbx_") and copy.__name__.startswith("_copy")
    ):
        raise ValueError(f"{copy.__qualname__} is not an FBX copy function")
    request = json.dumps([os.fspath(path), copy.__module__, copy.__name__, _encode(args, [])])
    with _LOCK:
        answer, failure = _ask(request.encode())
    if answer is None:
        raise RigFormatError(path, None, failure)
    try:
        tree, arrays = _unpack(answer)
    except (ValueError, KeyError, TypeError) as error:
        raise RigFormatError(path, None, f"the FBX reader's answer is broken ({error})") from None
    if isinstance(tree, dict) and "error" in tree:
        raise RigFormatError(path, None, tree["error"])
    return _decode(tree, arrays)


def _ask(request: bytes) -> tuple[bytes | None, str]:
    """The child's answer to ``request``, or None and why not. A child that has read
    files before and dies on this one may have died of them: a fresh one tries again."""
    global _WORKER
    failure = ""
    for _ in range(2):
        if _WORKER is None or _WORKER.loads >= MAX_LOADS or not _WORKER.alive():
            if _WORKER is not None:
                _WORKER.close()
            try:
                _WORKER = _Worker()
            except OSError as error:  # no interpreter to start, no file descriptors left
                _WORKER = None
                return None, f"cannot start the FBX reader ({error})"
        worker = _WORKER
        try:
            answer = worker.ask(request, TIMEOUT_SECONDS)
        except TimeoutError:
            worker.close()
            _WORKER = None
            return None, f"reading took over {TIMEOUT_SECONDS:g} s"
        if answer is not None:
            worker.loads += 1
            return answer, ""
        failure = worker.failure()
        worker.close()
        _WORKER = None
        if worker.loads == 0:
            break
    return None, failure


class _Worker:
    """One child interpreter answering requests on its pipes: each a length (8 bytes,
    little-endian) and that many bytes, both ways. It frees nothing it reads."""

    def __init__(self) -> None:
        path = os.pathsep.join([str(_PACKAGE_ROOT), os.environ.get("PYTHONPATH", "")])
        self.errors = tempfile.TemporaryFile()  # a file: a full pipe would block the child
        self.process = subprocess.Popen(
            [sys.executable, "-m", __name__],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.errors,
            env={**os.environ, "PYTHONPATH": path},
            bufsize=0,
        )
        self.loads = 0

    def alive(self) -> bool:
        return self.process.poll() is None

    def ask(
        self, request: bytes, timeout: float, clock: Callable[[], float] = time.monotonic
    ) -> bytes | None:
        """The answer, or None if the child is gone; TimeoutError after ``timeout``
        seconds of ``clock``."""
        deadline = clock() + timeout
        try:
            self.process.stdin.write(len(request).to_bytes(8, "little") + request)
            size = int.from_bytes(self._read(8, deadline, clock), "little")
            return self._read(size, deadline, clock)
        except (BrokenPipeError, EOFError):
            return None

    def _read(self, count: int, deadline: float, clock: Callable[[], float]) -> bytes:
        out, fd = bytearray(), self.process.stdout.fileno()
        while len(out) < count:
            left = deadline - clock()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                raise TimeoutError
            chunk = os.read(fd, min(count - len(out), 1 << 20))
            if not chunk:
                raise EOFError
            out += chunk
        return bytes(out)

    def failure(self) -> str:
        """Why the child died (after ``ask`` returned None)."""
        try:
            code = self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            code = self.process.wait()
        self.errors.seek(0)
        return _failure(code, self.errors.read())

    def close(self) -> None:
        """Stop the child (it leaves when its input ends) and forget it."""
        if self.alive():
            self.process.kill()
        self.process.wait()
        for stream in (self.process.stdin, self.process.stdout, self.errors):
            stream.close()


def _close_worker() -> None:
    if _WORKER is not None:
        _WORKER.close()


_LOCK = threading.Lock()  # one request at a time: the window reads from a worker thread
_WORKER: _Worker | None = None
atexit.register(_close_worker)


def _failure(code: int, stderr: bytes) -> str:
    if code < 0:
        return f"the FBX reader (ufbx) crashed on this file (signal {-code})"
    last = stderr.decode(errors="replace").strip().splitlines()[-1:] or ["no output"]
    if "MemoryError" in last[0]:
        return f"reading needs more than {MEMORY_BYTES >> 30} GB"
    return f"the FBX reader failed ({last[0]})"


# --- values across the pipe -------------------------------------------------------------


def _encode(value: Any, arrays: list[np.ndarray]) -> Any:
    """A JSON tree of ``value``; its arrays appended to ``arrays``, named by index."""
    if isinstance(value, np.ndarray):
        arrays.append(value)
        return {"$array": len(arrays) - 1}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {
            f.name: _encode(getattr(value, f.name), arrays) for f in dataclasses.fields(value)
        }
        return {"$class": [type(value).__module__, type(value).__name__], "fields": fields}
    if isinstance(value, dict):
        return {"$dict": [[_encode(k, arrays), _encode(v, arrays)] for k, v in value.items()]}
    if isinstance(value, list | tuple):
        return {"$list": [_encode(v, arrays) for v in value]}
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise TypeError(f"cannot send a {type(value).__name__} from the FBX reader")


def _decode(tree: Any, arrays: list[np.ndarray]) -> Any:
    if not isinstance(tree, dict):
        return tree
    if "$array" in tree:
        return arrays[tree["$array"]]
    if "$list" in tree:
        return [_decode(v, arrays) for v in tree["$list"]]
    if "$dict" in tree:
        return {_decode(k, arrays): _decode(v, arrays) for k, v in tree["$dict"]}
    module, name = tree["$class"]
    kind = getattr(_fbx_module(module), name)
    if not dataclasses.is_dataclass(kind):
        raise TypeError(f"{module}.{name} is not a dataclass")
    return kind(**{k: _decode(v, arrays) for k, v in tree["fields"].items()})


def _fbx_module(name: str):
    if not name.startswith(f"{__package__}.fbx_"):
        raise TypeError(f"{name} is not an FBX module of {__package__}")
    return importlib.import_module(name)


# --- the child ---------------------------------------------------------------------------


def _serve(request: bytes) -> bytes:
    """The .npz of one request's result, or of {"error": message} for a RigFormatError."""
    path, module, name, args = json.loads(request)
    copy = getattr(_fbx_module(module), name)
    try:
        tree = _encode(_read_here(path, copy, *_decode(args, [])), arrays := [])
    except RigFormatError as error:
        return _error_answer(error.reason)
    return _pack(tree, arrays)


def _error_answer(reason: str) -> bytes:
    return _pack({"error": reason}, [])


# An answer: its header's length (8 bytes, little-endian), the header (JSON: the tree
# and each array's dtype, shape and byte offset) and the arrays' bytes, back to back.
# Hundreds of small arrays: an .npz's per-member headers cost more than the read.
_DTYPE_KINDS = "biuf"  # booleans and numbers only: nothing that could hold objects


def _pack(tree: Any, arrays: list[np.ndarray]) -> bytes:
    parts, layout, offset = [], [], 0
    for array in arrays:
        data = np.ascontiguousarray(array)
        layout.append([data.dtype.str, list(data.shape), offset])
        parts.append(data.tobytes())
        offset += data.nbytes
    header = json.dumps({"tree": tree, "arrays": layout}).encode()
    return b"".join([len(header).to_bytes(8, "little"), header, *parts])


def _unpack(answer: bytes) -> tuple[Any, list[np.ndarray]]:
    """The tree and the arrays of ``_pack``'s bytes; ValueError if they do not fit."""
    size = int.from_bytes(answer[:8], "little")
    header = json.loads(answer[8 : 8 + size])
    data = bytearray(answer[8 + size :])  # writable: the arrays are the rig's own
    arrays = []
    for dtype, shape, offset in header["arrays"]:
        kind = np.dtype(dtype)
        count = int(np.prod(shape, dtype=np.int64))
        if kind.kind not in _DTYPE_KINDS or offset + count * kind.itemsize > len(data):
            raise ValueError(f"the FBX reader sent a {dtype} array that does not fit")
        arrays.append(np.frombuffer(data, kind, count, offset).reshape(shape))
    return header["tree"], arrays


def _read_here(path: str, copy: Callable[..., Any], *args: Any) -> Any:
    """``copy(scene, keep, *args)`` with the scene loaded in this process; every wrapper
    ``copy`` touches goes into ``keep``, which lives as long as the process: 0.0.5
    crashes when a wrapper is dropped, before or after its scene is freed."""
    try:
        import ufbx  # only the child loads the native reader
    except ImportError as error:  # missing, or broken (a wheel for another Python)
        reason = f"reading FBX needs the ufbx package (pip install ufbx): {error}"
        raise RigFormatError(path, None, reason) from None

    try:
        scene = ufbx.load_file(path)
    except ufbx.UfbxError as error:
        raise RigFormatError(path, None, f"not a readable FBX file ({error})") from None
    keep: list = [scene]
    _KEPT.append(keep)  # never dropped: a wrapper's dealloc reads freed memory
    try:
        return copy(scene, keep, *args)
    except (ufbx.UfbxError, ufbx.UseAfterFreeError, ValueError, IndexError) as error:
        raise RigFormatError(path, None, f"not a readable FBX file ({error})") from None


def main() -> None:
    """Answer requests until the input ends, then leave without clean-up (ufbx's
    objects would crash it)."""
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))
    requests, answers = sys.stdin.buffer, sys.stdout.buffer
    while len(head := requests.read(8)) == 8:
        try:
            answer = _serve(requests.read(int.from_bytes(head, "little")))
        except MemoryError:
            answer, head = _error_answer(f"reading needs more than {MEMORY_BYTES >> 30} GB"), b""
        answers.write(len(answer).to_bytes(8, "little") + answer)
        answers.flush()
        if not head:
            break  # after a MemoryError this process may be in no state to go on
    os._exit(0)


if __name__ == "__main__":
    main()
