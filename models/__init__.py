"""MJCF robots and arenas, shipped inside the wheel as ``wmrsim.models``."""
