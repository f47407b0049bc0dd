"""ufbx in a child process: the FBX readers' values cross back as numpy arrays.

ufbx 0.0.5's Python bindings read freed memory when a wrapper of a scene's element is
dropped, whether before or after the scene is freed (glibc's ``MALLOC_PERTURB_``
turns that into a crash every time; without it, a heap quietly corrupted, which
crashed later, once in a pure-Python line). So the scene and every wrapper live in a
child interpreter until it leaves with ``os._exit``, with nothing freed; a crash, a
hang or a runaway allocation there is a RigFormatError here, and the app's process
never holds a ufbx object.

``read_scene(path, copy, *args)`` runs ``copy(scene, keep, *args)`` in the child.
``copy`` is a module-level ``_copy*`` function of ``skeleton_core.io.fbx_*``; its
arguments are JSON values (dicts with int keys included). It returns dataclasses of
this package's FBX modules, lists, tuples, dicts, strings, numbers and numpy arrays,
which travel as one ``.npz`` (no pickle) and are rebuilt here.
"""

from __future__ import annotations

import dataclasses
import importlib
import io
import json
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import RigFormatError

# Wall time and address space the child may take (a 100 MB character needs ~2 GB).
TIMEOUT_SECONDS = 300.0
MEMORY_BYTES = 8 << 30
_PACKAGE_ROOT = Path(__file__).resolve().parents[2]
_KEPT: list[list] = []  # the child's ufbx objects, alive until it ends


def read_scene(path: str | os.PathLike, copy: Callable[..., Any], *args: Any) -> Any:
    """``copy(scene, keep, *args)`` of the ufbx scene of ``path``, run in a child
    process (see the module's notes). Raises RigFormatError naming the file."""
    if not (
        copy.__module__.startswith(f"{__package__}.fbx_") and copy.__name__.startswith("_copy")
    ):
        raise ValueError(f"{copy.__qualname__} is not an FBX copy function")
    request = json.dumps([os.fspath(path), copy.__module__, copy.__name__, _encode(args, [])])
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(_PACKAGE_ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    try:
        done = subprocess.run(
            [sys.executable, "-m", __name__],
            input=request.encode(),
            capture_output=True,
            env=env,
            timeout=TIMEOUT_SECONDS,
            check=False,
        )
    except subprocess.TimeoutExpired:
        raise RigFormatError(path, None, f"reading took over {TIMEOUT_SECONDS:g} s") from None
    if done.returncode != 0 or not done.stdout:
        raise RigFormatError(path, None, _failure(done.returncode, done.stderr))
    with np.load(io.BytesIO(done.stdout), allow_pickle=False) as archive:
        tree = json.loads(bytes(archive["tree"]).decode())
        arrays = [archive[f"a{k}"] for k in range(len(archive.files) - 1)]
    if isinstance(tree, dict) and "error" in tree:
        raise RigFormatError(path, None, tree["error"])
    return _decode(tree, arrays)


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
        tree, arrays = {"error": error.reason}, []
    out = io.BytesIO()
    payload = np.frombuffer(json.dumps(tree).encode(), np.uint8)
    np.savez(out, tree=payload, **{f"a{k}": a for k, a in enumerate(arrays)})
    return out.getvalue()


def _read_here(path: str, copy: Callable[..., Any], *args: Any) -> Any:
    """``copy(scene, keep, *args)`` with the scene loaded in this process; every wrapper
    ``copy`` touches goes into ``keep``, which lives as long as the process: 0.0.5
    crashes when a wrapper is dropped, before or after its scene is freed."""
    import ufbx  # only the child loads the native reader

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
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))
    result = _serve(sys.stdin.buffer.read())
    sys.stdout.buffer.write(result)
    sys.stdout.buffer.flush()
    os._exit(0)  # no interpreter clean-up: ufbx's objects would crash it


if __name__ == "__main__":
    main()
