"""skillforge: plugin-based robot skills for construction robotics.

The public API a plugin imports. Rendering defaults to EGL when there is no display, set before
MuJoCo is imported anywhere so headless machines never need a window system.
"""

from __future__ import annotations

import os as _os

if not (_os.environ.get("DISPLAY") or _os.environ.get("WAYLAND_DISPLAY")):
    _os.environ.setdefault("MUJOCO_GL", "egl")
    _os.environ.setdefault("PYOPENGL_PLATFORM", _os.environ["MUJOCO_GL"])
# llvmpipe's render threads cost more than they save on 48x48 frames (2.0 -> 1.2 ms measured) and
# compete with torch for the cores; set LP_NUM_THREADS yourself to override.
_os.environ.setdefault("LP_NUM_THREADS", "0")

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


def _register_gym_envs() -> None:
    """Make ``gymnasium.make("skillforge/<Task>-v0")`` work after ``import skillforge``; never fails import."""
    if _os.environ.get("SKILLFORGE_NO_GYM_REGISTER"):
        return
    try:
        from skillforge.plugin_manager import default_registry

        default_registry()
    except Exception:  # noqa: BLE001, S110 - a broken plugin is reported by `skillforge plugins`, not at import
        pass


_register_gym_envs()
