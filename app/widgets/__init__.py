"""Qt widgets that observe the state: viewport, joint tree, rotation editor, timeline, dialogs."""
