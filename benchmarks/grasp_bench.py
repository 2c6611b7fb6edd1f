"""What the grasp diagnostics share: one grasp env without rendering, for runs of the scripted expert."""

from __future__ import annotations


def expert_env(objects: str, per_tray: int = 1, overrides: tuple[str, ...] = ()):
    """A single grasp env on ``objects`` with ``per_tray`` of them in the tray, images off (the expert reads state);
    ``overrides`` are more ``task.KEY=VALUE`` settings."""
    from skillforge.config import compose
    from skillforge.env_factory import EnvFactory
    from skillforge.plugin_manager import load_plugins

    registry = load_plugins().registry
    resolved = compose(registry, ["task=grasp", f"task.objects.count={per_tray}", f"task.objects={objects}",
                                  "task.cameras.render=false", *overrides], need_learner=False)
    return EnvFactory(resolved.to_dict())(0)
