"""The glTF 2.0 container: the JSON document, its buffers, buffer views and accessors.

Everything here follows the specification (KhronosGroup/glTF, specification/2.0) and
treats the file as hostile: every index, offset and length is checked against the
bytes really there before anything is allocated, URIs stay inside the file's folder,
and every error is a RigFormatError naming the file and the JSON location
(``accessors[7]: ...``). Accessors are decoded as strided numpy views, never per
element in Python.
"""

from __future__ import annotations

import base64
import binascii
import json
import os
import struct
import urllib.parse
from pathlib import Path
from typing import Any

import numpy as np

from .. import native
from ..errors import RigFormatError
from .files import os_cause, read_bytes, read_referenced, referenced_error

GLB_MAGIC = b"glTF"
GLB_JSON_CHUNK = 0x4E4F534A
GLB_BIN_CHUNK = 0x004E4942

COMPONENT_TYPES = {
    5120: np.dtype("i1"),
    5121: np.dtype("u1"),
    5122: np.dtype("<i2"),
    5123: np.dtype("<u2"),
    5125: np.dtype("<u4"),
    5126: np.dtype("<f4"),
}
# Normalised integers to floats (spec 3.11): signed ones clamp at -1.
NORMALIZED_DIVISORS = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
TYPE_SHAPES = {
    "SCALAR": (1,),
    "VEC2": (2,),
    "VEC3": (3,),
    "VEC4": (4,),
    "MAT2": (2, 2),
    "MAT3": (3, 3),
    "MAT4": (4, 4),
}
# An accessor without a buffer view is zeros (then sparse values): its size is not
# bounded by the file, so it is bounded here.
MAX_UNBACKED_ELEMENTS = 1 << 25
# The JSON may point at the same bytes again and again (a thousand morph targets on one
# accessor, one mesh on a thousand nodes), so the bytes alone do not bound the work. A
# document decodes at most this many bytes (8 a component, the widest form) per byte of
# the file and its buffer files, past a floor for small files.
DECODE_BYTES_PER_FILE_BYTE = 64
DECODE_BYTES_FLOOR = 64 << 20


def decode_budget(file_bytes: int) -> int:
    """The bytes a document of ``file_bytes`` (file and buffer files) may decode."""
    return DECODE_BYTES_FLOOR + DECODE_BYTES_PER_FILE_BYTE * file_bytes


FLOAT64_MAX = float(np.finfo(np.float64).max)


class GltfDocument:
    """A parsed .gltf or .glb: the JSON (``json``) and lazily loaded, checked buffers.

    ``error(where, reason)`` makes the RigFormatError for a JSON location.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        data = read_bytes(path)
        self.budget = decode_budget(len(data))  # grows by each buffer file read
        self.decoded = 0  # bytes charged against it (``charge``)
        self._bin_chunk: memoryview | None = None
        if data[:4] == GLB_MAGIC:
            text, self._bin_chunk = split_glb(data, self.error)
        else:
            text = data
        try:
            document = json.loads(text.decode("utf-8-sig"))
        except UnicodeDecodeError:
            raise self.error(None, "the JSON is not UTF-8 text") from None
        except json.JSONDecodeError as error:
            raise RigFormatError(path, error.lineno, f"not valid JSON: {error.msg}") from None
        except RecursionError:
            raise self.error(None, "the JSON is nested too deeply") from None
        if not isinstance(document, dict):
            raise self.error(None, "a glTF document must be a JSON object")
        self.json: dict[str, Any] = document
        version = self.get(document, "asset", dict, "").get("version")
        if not (isinstance(version, str) and version.split(".")[0] == "2"):
            raise self.error("asset.version", f"{version!r} is not glTF 2.x")
        self._buffers: dict[int, memoryview] = {}
        self._arrays: dict[str, list] = {}  # the top-level arrays, checked

    # --- errors and checked lookups ------------------------------------------------

    def error(self, where: str | None, reason: str) -> RigFormatError:
        return RigFormatError(self.path, None, f"{where}: {reason}" if where else reason)

    def charge(self, nbytes: int, where: str) -> None:
        """Count ``nbytes`` about to be decoded for ``where``; refuse past the budget."""
        self.decoded += nbytes
        if self.decoded > self.budget:
            raise self.error(
                where,
                f"the file asks for more than {self.budget >> 20} MiB of decoded data, its "
                f"budget ({DECODE_BYTES_PER_FILE_BYTE} bytes a byte of file, past "
                f"{DECODE_BYTES_FLOOR >> 20} MiB)",
            )

    def get(self, obj: dict, key: str, kind: type | tuple, where: str, default: Any = ...):
        """``obj[key]`` checked to be of ``kind`` (``default`` when absent, if given)."""
        if key not in obj:
            if default is ...:
                raise self.error(where or None, f"'{key}' is required")
            return default
        value = obj[key]
        if type(value) is kind:  # the usual case, at a few calls a node, accessor and view
            return value
        kinds = kind if isinstance(kind, tuple) else (kind,)
        # JSON booleans are not integers here, however Python sees them.
        if isinstance(value, bool) and bool not in kinds:
            value = None
        if not isinstance(value, kinds):
            place = f"{where}.{key}" if where else key
            names = " or ".join(k.__name__ for k in kinds)
            raise self.error(place, f"expected {names}, got {obj[key]!r:.60}")
        return value

    def index(self, obj: dict, key: str, array: str, where: str, default: Any = ...) -> int:
        """``obj[key]`` as a valid index into the top-level array ``array``."""
        if key not in obj and default is not ...:
            return default
        value = self.get(obj, key, int, where)
        size = len(self.items(array))
        if not 0 <= value < size:
            raise self.error(f"{where}.{key}", f"{value} is not an index of {array} ({size})")
        return value

    def items(self, array: str) -> list:
        """The top-level array ``array`` (empty when absent), each entry an object.

        Checked on the first lookup only: readers look arrays up once per index, so
        checking every time made loading quadratic in the file's size.
        """
        try:
            return self._arrays[array]
        except KeyError:
            values = self._arrays[array] = self._checked_array(array)
            return values

    def _checked_array(self, array: str) -> list:
        """The top-level array ``array`` checked entry by entry (the JSON is never changed
        after parsing, so once is enough)."""
        values = self.get(self.json, array, list, "", [])
        for k, value in enumerate(values):
            if not isinstance(value, dict):
                raise self.error(f"{array}[{k}]", "expected an object")
        return values

    # --- GLB ----------------------------------------------------------------------

    # --- buffers and views -------------------------------------------------------

    def buffer(self, index: int) -> memoryview:
        """Buffer ``index``'s bytes, exactly ``byteLength`` of them, checked once."""
        if index in self._buffers:
            return self._buffers[index]
        where = f"buffers[{index}]"
        spec = self.items("buffers")[index]
        length = self.get(spec, "byteLength", int, where)
        uri = self.get(spec, "uri", str, where, None)
        if uri is None:
            if index != 0 or self._bin_chunk is None:
                raise self.error(where, "has no uri and there is no GLB binary chunk for it")
            data = self._bin_chunk
        elif uri.startswith("data:"):
            data = data_uri_bytes(uri, f"{where}.uri", self.error)
        else:  # a file the user did not name: errors name the glTF file and buffer
            name = urllib.parse.unquote(urllib.parse.urlsplit(uri).path)
            data = read_referenced(self._inside_folder(uri, where), self.path, where, name, length)
            self.budget += DECODE_BYTES_PER_FILE_BYTE * len(data)
        if length < 0 or length > len(data):
            raise self.error(where, f"byteLength is {length}, but it holds {len(data)} bytes")
        self._buffers[index] = memoryview(data)[:length]
        return self._buffers[index]

    def _inside_folder(self, uri: str, where: str) -> Path:
        """A relative URI as a path inside the file's folder; anything else is refused."""
        parsed = urllib.parse.urlsplit(uri)
        relative = urllib.parse.unquote(parsed.path)
        if parsed.scheme or parsed.netloc or Path(relative).is_absolute() or not relative:
            raise self.error(f"{where}.uri", f"{uri!r:.80} is not a path relative to the file")
        folder = self.path.parent.resolve()
        try:
            target = (folder / relative).resolve()
        except (OSError, RuntimeError) as error:  # RuntimeError: a symbolic link loop
            cause = os_cause(error) if isinstance(error, OSError) else "a loop of symbolic links"
            raise referenced_error(self.path, where, relative, cause) from None
        if not target.is_relative_to(folder):
            raise self.error(f"{where}.uri", f"{uri!r:.80} leads outside the file's folder")
        return target

    def buffer_view(self, index: int) -> tuple[memoryview, int | None]:
        """(bytes of buffer view ``index``, its byteStride or None)."""
        where = f"bufferViews[{index}]"
        spec = self.items("bufferViews")[index]
        buffer = self.buffer(self.index(spec, "buffer", "buffers", where))
        offset = self.get(spec, "byteOffset", int, where, 0)
        length = self.get(spec, "byteLength", int, where)
        stride = self.get(spec, "byteStride", int, where, None)
        if offset < 0 or length < 0 or offset + length > len(buffer):
            raise self.error(
                where, f"bytes {offset}..{offset + length} lie outside its buffer ({len(buffer)})"
            )
        if stride is not None and not (4 <= stride <= 252 and stride % 4 == 0):
            raise self.error(f"{where}.byteStride", f"{stride} is not a multiple of 4 in 4..252")
        return buffer[offset : offset + length], stride

    # --- accessors -----------------------------------------------------------------

    def accessor(
        self, index: int, as_float: bool = True, float_dtype=np.float64, copy: bool = True
    ) -> np.ndarray:
        """Accessor ``index`` decoded: (count, n) for scalars and vectors, (count, n, n)
        row-major for matrices. Floats of ``float_dtype`` (normalised integers decoded) when
        ``as_float``; else the integer components as stored (possibly a read-only view
        of the file's bytes). ``copy=False``: floats stored as ``float_dtype`` come back
        as such a view too (vectors and scalars; not checked, like integers)."""
        values, spec = self._stored(index)
        if not as_float:
            if values.dtype.kind == "f":
                raise self.error(
                    f"accessors[{index}].componentType", "expected integers, got floats"
                )
            return values
        if not copy and values.dtype == float_dtype and values.ndim == 2:
            return values
        return self._decoded(values, spec, float_dtype)[0]

    def float_accessor(self, index: int, float_dtype=np.float64) -> tuple[np.ndarray, bool]:
        """``accessor(index)`` as floats, and whether they are all finite (float vectors
        are decoded and checked in one pass)."""
        return self._decoded(*self._stored(index), float_dtype)

    def _stored(self, index: int) -> tuple[np.ndarray, dict]:
        """Accessor ``index``'s components as stored, and its checked spec."""
        where = f"accessors[{index}]"
        spec = self.items("accessors")[index]
        component = self.get(spec, "componentType", int, where)
        if component not in COMPONENT_TYPES:
            raise self.error(f"{where}.componentType", f"{component} is not a glTF type")
        kind = self.get(spec, "type", str, where)
        if kind not in TYPE_SHAPES:
            raise self.error(f"{where}.type", f"{kind!r} is not a glTF accessor type")
        count = self.get(spec, "count", int, where)
        if count < 1:
            raise self.error(f"{where}.count", f"{count} is not a positive count")
        normalized = self.get(spec, "normalized", bool, where, False)
        if normalized and component not in NORMALIZED_DIVISORS:
            raise self.error(f"{where}.normalized", "only 8- and 16-bit integers normalise")
        dtype, shape = COMPONENT_TYPES[component], TYPE_SHAPES[kind]

        if "bufferView" in spec:
            values = self._strided(spec, where, count, dtype, shape)  # a view: no copy yet
            self.charge(8 * values.size, where)
        else:
            if count * int(np.prod(shape)) > MAX_UNBACKED_ELEMENTS:
                raise self.error(where, f"{count} elements with no bufferView: too many")
            self.charge(8 * count * int(np.prod(shape)), where)
            values = np.zeros((count, *shape), dtype=dtype)
        if "sparse" in spec:
            values = self._apply_sparse(spec, where, values, dtype, shape)
        return values, spec

    def _decoded(self, values: np.ndarray, spec: dict, float_dtype) -> tuple[np.ndarray, bool]:
        """(stored values as ``float_dtype``, whether all are finite)."""
        if values.dtype.kind == "f" and values.ndim == 2:
            out = np.empty(values.shape, dtype=float_dtype)
            return out, native.floats_within(values, FLOAT64_MAX, out)
        with np.errstate(invalid="ignore"):  # NaNs in the file: the callers check values
            out = values.astype(float_dtype)
        if spec.get("normalized"):
            component = spec["componentType"]
            out /= NORMALIZED_DIVISORS[component]
            if values.dtype.kind == "i":
                np.maximum(out, -1.0, out=out)
        if values.ndim == 3:  # matrices, stored column by column
            out = np.swapaxes(out, 1, 2)
        return out, values.dtype.kind != "f" or bool(np.isfinite(out).all())

    def _strided(self, spec, where, count, dtype, shape) -> np.ndarray:
        """A strided read-only view of the accessor's elements inside its buffer view."""
        view, stride = self.buffer_view(self.index(spec, "bufferView", "bufferViews", where))
        offset = self.get(spec, "byteOffset", int, where, 0)
        if offset < 0 or offset % dtype.itemsize:
            raise self.error(f"{where}.byteOffset", f"{offset} is not aligned to its components")
        if len(shape) == 2:
            # Matrix columns start on 4-byte boundaries (spec 3.6.2.4).
            column = -(-shape[0] * dtype.itemsize // 4) * 4
            element, strides = shape[1] * column, (column, dtype.itemsize)
        else:
            element, strides = shape[0] * dtype.itemsize, (dtype.itemsize,)
        stride = stride or element
        if stride < element:
            raise self.error(where, f"byteStride {stride} is smaller than an element ({element})")
        needed = offset + stride * (count - 1) + element
        if needed > len(view):
            raise self.error(
                where,
                f"bufferView {spec['bufferView']} holds {len(view)} bytes, accessor needs {needed}",
            )
        return np.ndarray(
            (count, *shape), dtype=dtype, buffer=view, offset=offset, strides=(stride, *strides)
        )

    def _apply_sparse(self, spec, where, values, dtype, shape) -> np.ndarray:
        where = f"{where}.sparse"
        sparse = self.get(spec, "sparse", dict, where)
        count = self.get(sparse, "count", int, where)
        if not 1 <= count <= len(values):
            raise self.error(f"{where}.count", f"{count} is not in 1..{len(values)}")
        index_spec = self.get(sparse, "indices", dict, where)
        index_type = self.get(index_spec, "componentType", int, f"{where}.indices")
        if index_type not in (5121, 5123, 5125):
            raise self.error(f"{where}.indices.componentType", f"{index_type} is not unsigned")
        value_spec = self.get(sparse, "values", dict, where)
        indices = self._sparse_part(
            index_spec, f"{where}.indices", count, COMPONENT_TYPES[index_type], (1,)
        )
        replacements = self._sparse_part(value_spec, f"{where}.values", count, dtype, shape)
        indices = indices.reshape(-1).astype(np.int64)
        if np.any(np.diff(indices) <= 0) or indices[-1] >= len(values):
            raise self.error(
                f"{where}.indices", f"must increase strictly and stay below {len(values)}"
            )
        values = np.array(values)  # a writable copy
        values[indices] = replacements
        return values

    def _sparse_part(self, spec, where, count, dtype, shape) -> np.ndarray:
        # Sparse indices and values are tightly packed (no byteStride), like a
        # non-vertex accessor.
        view, _ = self.buffer_view(self.index(spec, "bufferView", "bufferViews", where))
        offset = self.get(spec, "byteOffset", int, where, 0)
        element = int(np.prod(shape)) * dtype.itemsize
        if offset < 0 or offset + element * count > len(view):
            raise self.error(
                where, f"needs {offset + element * count} bytes, its view holds {len(view)}"
            )
        return np.frombuffer(
            view, dtype=dtype, count=count * int(np.prod(shape)), offset=offset
        ).reshape(count, *shape)


def split_glb(data: bytes, error) -> tuple[bytes, memoryview | None]:
    """The JSON chunk of a binary glTF and its BIN chunk (a view, not a copy) if any.
    ``error(where, reason)`` makes the RigFormatError to raise."""
    view = memoryview(data)
    if len(data) < 20:
        raise error(None, "a GLB file needs a 12-byte header and a JSON chunk")
    _, version, length = struct.unpack_from("<4sII", data, 0)
    if version != 2:
        raise error(None, f"GLB version {version}, not 2")
    if length > len(data):
        raise error(None, f"the GLB header says {length} bytes; the file has {len(data)}")
    chunks: list[tuple[int, memoryview]] = []
    offset = 12
    while offset + 8 <= length:
        size, kind = struct.unpack_from("<II", data, offset)
        if offset + 8 + size > length:
            raise error(None, f"GLB chunk {len(chunks)} runs past the end of the file")
        chunks.append((kind, view[offset + 8 : offset + 8 + size]))
        offset += 8 + size
    if not chunks or chunks[0][0] != GLB_JSON_CHUNK:
        raise error(None, "a GLB file must start with a JSON chunk")
    binary = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == GLB_BIN_CHUNK else None
    return bytes(chunks[0][1]), binary


def data_uri_bytes(uri: str, where: str, error) -> bytes:
    """The bytes of a base64 ``data:`` URI; ``error(where, reason)`` if it is not one."""
    header, comma, payload = uri.partition(",")
    if not comma or not header.endswith(";base64"):
        raise error(where, "a data URI must be base64")
    try:
        return base64.b64decode(payload, validate=True)
    except (binascii.Error, ValueError):
        raise error(where, "the data URI is not valid base64") from None
