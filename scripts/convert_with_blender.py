"""Convert a glTF character to FBX and USD with Blender, as a user's pipeline would
(for the README's FBX and USD pictures; bpy is not a project dependency).

    /var/tmp/bpyvenv/bin/python scripts/convert_with_blender.py IN.glb OUT.fbx OUT.usdc

Blender's default export settings, animations included: its FBX in centimetres with a
y-up axis conversion, its USD z-up in metres with every animated prim time-sampled.
"""

from __future__ import annotations

import sys

import bpy

if __name__ == "__main__":
    source, fbx, usd = sys.argv[-3:]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=source)
    bpy.ops.export_scene.fbx(filepath=fbx, add_leaf_bones=False, bake_anim=True)
    bpy.ops.wm.usd_export(filepath=usd, export_animation=True)
