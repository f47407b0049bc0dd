"""Rendering for window and batch alike: the scene on any plotter, its maps, off-screen output."""
