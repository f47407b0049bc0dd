"""Rigscope's application: the Qt window, the VTK scene and the command line."""
