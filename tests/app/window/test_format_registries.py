"""The format registries and the file dialogs agree: every suffix a dialog offers is one
the registry reads or writes, and no other."""

from __future__ import annotations

import re

from app.render.mesh_formats import EXPORT_SUFFIXES, MESH_FORMATS
from app.window.exports import MESH_FILTER
from app.window.rig_opening import RIG_FILTER
from skeleton_core.io.rig_files import RIG_LOADERS


def offered(file_filter: str) -> set[str]:
    """The suffixes a Qt name filter lists ("glTF (*.gltf *.glb);;All files (*)")."""
    return set(re.findall(r"\*(\.\w+)", file_filter))


def test_the_open_dialog_offers_exactly_the_loaders_suffixes():
    assert offered(RIG_FILTER) == set(RIG_LOADERS)
    assert offered(RIG_FILTER.split(";;")[0]) == set(RIG_LOADERS)  # "Rigs (...)": all


def test_the_export_dialog_offers_exactly_the_writers_suffixes():
    assert offered(MESH_FILTER) == set(MESH_FORMATS) == set(EXPORT_SUFFIXES)
    assert len(MESH_FILTER.split(";;")) == len(MESH_FORMATS)  # one filter a format
