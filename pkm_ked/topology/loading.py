"""``load_robot``: read, validate, check and build a robot file in one call."""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from ..errors import ModelError
from ..model.robot import Robot
from .build import build_robot
from .checks import check
from .expand import expand_limbs
from .issues import validation_issues
from .schema import RobotFile
from .yaml_io import read

__all__ = ["load_robot", "robot_json_schema"]


def load_robot(path_or_text: str | Path) -> Robot:
    """The :class:`pkm_ked.model.robot.Robot` described by a robot file.

    ``path_or_text`` is a path (``Path``, or a string naming a file or ending in .yaml/.yml)
    or the YAML text itself. Raises :class:`pkm_ked.errors.ModelError` listing every problem
    found, each with file, line, column, YAML path, expected and actual value.
    """
    doc = read(path_or_text)
    try:
        spec = RobotFile.model_validate(doc.data)
    except ValidationError as err:
        raise ModelError(validation_issues(doc, RobotFile, err)) from None
    limbs = expand_limbs(spec.limbs)
    issues = check(doc, spec, limbs)
    if issues:
        raise ModelError(issues)
    return build_robot(doc, spec, limbs)


def robot_json_schema() -> dict:
    """JSON Schema of the robot file (pydantic's, with quantities as number-or-string)."""
    return RobotFile.model_json_schema()
