"""The typed exception tree. Every message is one line naming the thing and the fix."""

from __future__ import annotations


class SkillforgeError(Exception):
    """Base of every error skillforge raises on purpose."""

    def __str__(self) -> str:  # one line, also when it quotes what a user typed with a newline in it
        return " ".join(super().__str__().splitlines())


class PluginError(SkillforgeError):
    """A plugin failed to import or register, or two plugins claim the same name."""


class UnknownComponentError(SkillforgeError):
    """A robot, task, learner, reward or skill name that no plugin registered."""


class ConfigError(SkillforgeError):
    """An override or config file that does not fit the resolved config."""


class RobotModelError(SkillforgeError):
    """A robot description that cannot be loaded or does not match its model file."""


class IKError(SkillforgeError):
    """Inverse kinematics was asked something it cannot answer (bad target, unknown frame)."""


class SceneError(SkillforgeError):
    """A scene that cannot be assembled (missing asset, broken mesh, name clash)."""


class RunDirectoryError(SkillforgeError):
    """A run directory that is missing, incomplete, or would be overwritten."""


class CheckpointError(SkillforgeError):
    """A checkpoint that is missing, corrupt or does not fit the model."""


class ActionError(SkillforgeError):
    """An action with the wrong shape or non-finite values."""


class SkillError(SkillforgeError):
    """A skill expression that does not parse, names an unknown skill, or a skill that cannot run."""


class DatasetError(SkillforgeError):
    """A demonstration dataset that is missing, truncated, corrupt or of another format version."""


class Interrupted(KeyboardInterrupt):
    """A run stopped by Ctrl-C or SIGTERM after it saved what it had; the message says how to go on.

    ``summary`` holds the learner's numbers up to the stop, which the run's summary.json keeps."""

    def __init__(self, message: str, summary: dict | None = None) -> None:
        super().__init__(message)
        self.summary = dict(summary or {})
