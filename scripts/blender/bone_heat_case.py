"""Part 2 (Blender's Python, bpy) of scripts/blender_bone_heat.py: the case's mesh and
one deforming bone per segment (head = start, tail = end), then Blender's own
"With Automatic Weights" (``parent_set(type='ARMATURE_AUTO')``, its bone heat). Writes
its weights, summed per column (a joint's several segments are several bones), and the
seconds the parenting took."""

import sys
import time

import bpy
import numpy as np

case = np.load(sys.argv[-2])
vertices, faces = case["vertices"], case["faces"]
starts, ends, columns = case["starts"], case["ends"], case["columns"]

bpy.ops.wm.read_factory_settings(use_empty=True)
mesh = bpy.data.meshes.new("skin")
mesh.from_pydata(vertices.tolist(), [], faces.tolist())
mesh.update()
skin = bpy.data.objects.new("skin", mesh)
bpy.context.scene.collection.objects.link(skin)
armature_data = bpy.data.armatures.new("rig")
armature = bpy.data.objects.new("rig", armature_data)
bpy.context.scene.collection.objects.link(armature)
bpy.context.view_layer.objects.active = armature
bpy.ops.object.mode_set(mode="EDIT")
names = []
for k, (start, end) in enumerate(zip(starts, ends, strict=True)):
    if not np.any(end - start):  # Blender drops a bone of no length
        continue
    bone = armature_data.edit_bones.new(f"segment{k}")
    bone.head, bone.tail = start.tolist(), end.tolist()
    bone.use_deform = True
    names.append((bone.name, int(columns[k])))
bpy.ops.object.mode_set(mode="OBJECT")

bpy.ops.object.select_all(action="DESELECT")
skin.select_set(True)
armature.select_set(True)
bpy.context.view_layer.objects.active = armature
began = time.perf_counter()
bpy.ops.object.parent_set(type="ARMATURE_AUTO")
seconds = time.perf_counter() - began

weights = np.zeros((len(vertices), int(columns.max()) + 1))
index = {group.index: group.name for group in skin.vertex_groups}
column_of = dict(names)
for vertex in mesh.vertices:
    for element in vertex.groups:
        weights[vertex.index, column_of[index[element.group]]] += element.weight
np.savez(sys.argv[-1], weights=weights, seconds=seconds)
