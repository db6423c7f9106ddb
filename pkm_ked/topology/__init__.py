"""Robot files: reading (YAML), validation (schema, checks) and building the model.

``load_robot(path_or_text)`` is the entry point; see docs/robot_file.md for the format.
"""

from __future__ import annotations

from .loading import load_robot, robot_json_schema

__all__ = ["load_robot", "robot_json_schema"]
