"""Deformation: the skinning methods behind one seam, normals, and the posed skin.

A new method is a new module with a ``Deformer`` subclass plus one line in
``DEFORMERS``; modules are imported only when their method is first used.
"""

from __future__ import annotations

import importlib

from ..model.skin_weights import Influences, SkinWeights
from .base import Deformer
from .normals import VertexNormals

# method name -> "module:class"; a leading dot means a module of this package.
DEFORMERS: dict[str, str] = {
    "lbs": ".lbs:LinearBlendSkinning",
    "dqs": ".dqs:DualQuaternionSkinning",
    "cor": ".cor:CentresOfRotationSkinning",
}


def deformer_class(method: str) -> type[Deformer]:
    """The Deformer subclass registered as ``method``; ValueError names the known ones."""
    if method not in DEFORMERS:
        known = ", ".join(repr(name) for name in DEFORMERS)
        raise ValueError(f"unknown skinning method {method!r}; known: {known}")
    module, _, cls = DEFORMERS[method].partition(":")
    return getattr(importlib.import_module(module, __name__), cls)


__all__ = ["DEFORMERS", "Deformer", "Influences", "SkinWeights", "VertexNormals", "deformer_class"]
