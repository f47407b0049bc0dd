"""Mutated glTF files: a load either succeeds or raises RigFormatError, and what it
allocates stays within the reader's decode budget for the file's size (no clock: the
work a file can cause is bounded by the reader, and checked here as memory)."""

from __future__ import annotations

import copy
import json
import random
import struct
import tracemalloc
from pathlib import Path

import gltf_reference as gref
import pytest
from conftest import GLTF_SAMPLES as SAMPLES

from skeleton_core import Rig, RigFormatError, load_rig
from skeleton_core.io import gltf_container
from skeleton_core.io.gltf_container import decode_budget

MUTATIONS_PER_SAMPLE = 120
ODD_VALUES = [
    None,
    -1,
    0,
    3,
    2**31,
    10**15,
    -(10**15),
    1.5,
    float("-1e308"),
    "x",
    "",
    [],
    {},
    True,
    [0] * 20,
    {"a": 1},
]


def paths_in(value, prefix=()):
    """Every (path, value) in a JSON tree, containers included."""
    yield prefix, value
    if isinstance(value, dict):
        for key, child in value.items():
            if key != "uri":  # keep the buffers: their bytes get mutated below
                yield from paths_in(child, (*prefix, key))
    elif isinstance(value, list):
        for k, child in enumerate(value):
            yield from paths_in(child, (*prefix, k))


def mutate_json(document: dict, rng: random.Random) -> dict:
    document = copy.deepcopy(document)
    for _ in range(rng.randint(1, 3)):
        paths = [p for p, _ in paths_in(document) if p]
        path = rng.choice(paths)
        parent = document
        for key in path[:-1]:
            parent = parent[key]
        if rng.random() < 0.25 and isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent[path[-1]] = copy.deepcopy(rng.choice(ODD_VALUES))
    return document


def to_glb(document: dict, buffers: list[bytes]) -> bytes:
    """The same file as a GLB, buffer 0 in the binary chunk."""
    document = copy.deepcopy(document)
    document["buffers"][0].pop("uri")
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    blob = buffers[0] + b"\0" * (-len(buffers[0]) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text
    body += struct.pack("<II", len(blob), 0x004E4942) + blob
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def load_checked(path: Path) -> Exception | None:
    """Load ``path``: a rig, or a RigFormatError naming the file (returned); either way,
    the most the load held at once (traced, numpy's arrays included) stays within the
    decode budget of its size."""
    already = tracemalloc.is_tracing()
    if not already:
        tracemalloc.start()
    refused = None
    try:
        before = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        try:
            assert isinstance(load_rig(path), Rig)
        except RigFormatError as error:
            assert str(error).startswith(str(path))
            refused = error
        peak = tracemalloc.get_traced_memory()[1] - before
    finally:
        if not already:
            tracemalloc.stop()
    budget = decode_budget(path.stat().st_size)
    assert peak <= budget, f"loading held {peak >> 20} MiB, past its {budget >> 20} MiB budget"
    return refused


@pytest.mark.parametrize("sample", SAMPLES)
def test_json_mutations_raise_only_format_errors(gltf_dir, tmp_path, sample):
    document = json.loads((gltf_dir / f"{sample}.gltf").read_text())
    rng = random.Random(sample)
    path = tmp_path / "mutant.gltf"
    for _ in range(MUTATIONS_PER_SAMPLE):
        path.write_text(json.dumps(mutate_json(document, rng)))
        load_checked(path)


@pytest.mark.parametrize("sample", SAMPLES)
def test_byte_mutations_of_gltf_and_glb_raise_only_format_errors(gltf_dir, tmp_path, sample):
    source = gltf_dir / f"{sample}.gltf"
    document, buffers = gref.load(source)
    rng = random.Random(f"bytes {sample}")
    for suffix, original in ((".gltf", source.read_bytes()), (".glb", to_glb(document, buffers))):
        path = tmp_path / f"mutant{suffix}"
        for _ in range(MUTATIONS_PER_SAMPLE // 2):
            data = bytearray(original)
            for _ in range(rng.randint(1, 8)):
                data[rng.randrange(len(data))] = rng.randrange(256)
            if rng.random() < 0.2:
                data = data[: rng.randrange(len(data))]
            path.write_bytes(bytes(data))
            load_checked(path)


@pytest.mark.parametrize("copies", ["targets", "primitives", "nodes"])
def test_a_file_pointing_at_its_bytes_again_and_again_is_refused_within_budget(
    gltf_dir, tmp_path, monkeypatch, copies
):
    """JSON that reuses one mesh's accessors thousands of times would decode far more
    than the file holds: the reader refuses at its budget, having held no more. The
    floor is lowered to 1 MiB so that a few thousand copies pass it (the real 64 MiB
    needs ten times as many, and seconds of loading)."""
    monkeypatch.setattr(gltf_container, "DECODE_BYTES_FLOOR", 1 << 20)
    document = json.loads((gltf_dir / "RiggedFigure.gltf").read_text())
    mesh = document["meshes"][0]
    primitive = mesh["primitives"][0]
    if copies == "targets":
        primitive["targets"] = [{"POSITION": primitive["attributes"]["POSITION"]}] * 5000
    elif copies == "primitives":
        mesh["primitives"] = [primitive] * 2000
    else:
        node = next(n for n in document["nodes"] if "skin" in n and "mesh" in n)
        first = len(document["nodes"])
        document["nodes"] += [{"mesh": node["mesh"], "skin": node["skin"]}] * 2000
        # Roots of the scene: the reader reads the scene's mesh nodes, as the spec says.
        document["scenes"][document.get("scene", 0)]["nodes"] += list(range(first, first + 2000))
    path = tmp_path / f"{copies}.gltf"
    path.write_text(json.dumps(document))
    error = load_checked(path)
    assert error is not None and "MiB of decoded data" in str(error)
