"""Bundled YAML scenarios, shipped inside the wheel as ``wmrsim.scenarios``."""
