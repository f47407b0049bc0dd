"""The weights in the window: the Diagnostics dock, its views and repairs as undo steps."""
