"""The rig's document: its parts on one undo stack, the undo commands, crash recovery."""
