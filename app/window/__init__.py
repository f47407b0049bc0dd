"""The main window and its parts: actions, menus, editing, exports, the skinning selector, launch."""
