"""skillforge: plugin-based robot skills for construction robotics.

The public API a plugin imports. Importing it loads no plugin and changes no environment variable;
``skillforge.gym_ids`` only arranges for the tasks' gymnasium ids to exist once gymnasium is imported.
"""

from __future__ import annotations

from skillforge import gym_ids as _gym_ids
from skillforge.errors import (
    ActionError,
    CheckpointError,
    ConfigError,
    IKError,
    PluginError,
    RobotModelError,
    RunDirectoryError,
    SceneError,
    SkillError,
    SkillforgeError,
    UnknownComponentError,
)
from skillforge.hooks import hookimpl

__version__ = "0.1.0"

__all__ = [
    "ActionError",
    "CheckpointError",
    "ConfigError",
    "IKError",
    "PluginError",
    "RobotModelError",
    "RunDirectoryError",
    "SceneError",
    "SkillError",
    "SkillforgeError",
    "UnknownComponentError",
    "__version__",
    "hookimpl",
]

_gym_ids.install()
