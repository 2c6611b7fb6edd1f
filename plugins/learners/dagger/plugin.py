"""Registers the ``dagger`` learner. Its policies load through the ``policies`` plugin; torch-free at import."""

from __future__ import annotations

from typing import Any

from skillforge.hooks import hookimpl


def make_dagger(config: Any) -> Any:
    from skillforge.plugins.learners.dagger.learner import DaggerLearner

    return DaggerLearner(config)


@hookimpl
def skillforge_register_learners(registrar) -> None:
    from skillforge.plugins.learners.dagger.config import DaggerConfig

    registrar.add("dagger", make_dagger, DaggerConfig,
                  "DAgger: imitate the task's scripted expert from the policy's own observations (worker envs)",
                  shorthands={"resume": "resume", "init": "init"})
