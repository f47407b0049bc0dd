"""Rendering shared by the window and batch mode: the scene on any pyvista plotter, its maps, off-screen output."""
