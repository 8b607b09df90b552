"""The document: shot + recipe + rig, cached evaluation, events and undoable edits (no Qt)."""
