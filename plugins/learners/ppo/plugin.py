"""Registers the ``ppo`` learner. Its policies load through the ``policies`` plugin (``policies/loader.py``).

Kept free of torch imports: every env worker loads the plugins, and a worker never needs torch.
"""

from __future__ import annotations

from typing import Any

from skillforge.hooks import hookimpl


def make_ppo(config: Any) -> Any:
    from skillforge.plugins.learners.ppo.learner import PPOLearner

    return PPOLearner(config)


def upgrade(section: dict[str, Any]) -> dict[str, Any]:
    from skillforge.plugins.learners.ppo.config import upgrade as upgrade_section

    return upgrade_section(section)


@hookimpl
def skillforge_register_learners(registrar) -> None:
    from skillforge.plugins.learners.ppo.config import PPOConfig

    registrar.add("ppo", make_ppo, PPOConfig,
                  "PPO from rsl-rl: CNN actor-critic on env worker processes, checkpoints, torchrun scale-out",
                  shorthands={"resume": "resume", "init": "init"}, upgrade=upgrade)
