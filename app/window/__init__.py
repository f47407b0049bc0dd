"""The main window and its parts: actions, editing, exports, the skinning selector, launch."""
