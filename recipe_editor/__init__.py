"""Recipe Editor: animation recipes as live-linked keyframe splines."""

__version__ = "0.1.0"
