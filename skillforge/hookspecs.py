"""The plugin contract: every hook skillforge calls, with what it is for.

Plugins implement these with ``@skillforge.hookimpl`` and are found through the ``skillforge``
entry-point group (built-ins included). Hooks are always called with keyword arguments.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import pluggy

if TYPE_CHECKING:
    from skillforge.registry import Registrar
    from skillforge.runs import RunContext
    from skillforge.tracing.events import EpisodeEnd, EpisodeStart, SkillEnd, SkillStart, StepRecord, TrainingLog

hookspec = pluggy.HookspecMarker("skillforge")


@hookspec
def skillforge_register_robots(registrar: Registrar) -> None:
    """Register robot plugins with ``registrar.add(name, factory, config_cls, description)``.

    The factory takes the robot's config dataclass and returns a :class:`skillforge.robot.Robot`.
    """


@hookspec
def skillforge_register_tasks(registrar: Registrar) -> None:
    """Register task plugins.

    The factory is called as ``factory(config, robot=Robot, reward=Reward | None, reward_name=str)`` and
    returns a gymnasium env (usually a :class:`skillforge.env.RobotTaskEnv`). Keyword defaults given to
    ``registrar.add`` name the task's default ``robot`` and ``reward`` and its ``gym_id``.
    """


@hookspec
def skillforge_register_learners(registrar: Registrar) -> None:
    """Register learner plugins: the factory takes the config and returns a :class:`Learner`."""


@hookspec
def skillforge_register_rewards(registrar: Registrar) -> None:
    """Register reward plugins: the factory takes the config and returns a reward callable."""


@hookspec
def skillforge_register_skills(registrar: Registrar) -> None:
    """Register skills: the factory takes the skill's config and returns a runnable skill."""


@hookspec
def skillforge_run_start(run: RunContext) -> None:
    """A run begins: its directory exists and its resolved config is written."""


@hookspec
def skillforge_run_end(run: RunContext, summary: dict[str, Any]) -> None:
    """A run ends, normally or not; ``summary`` is what goes to ``summary.json``."""


@hookspec
def skillforge_episode_start(run: RunContext, event: EpisodeStart) -> None:
    """An episode begins, after the env's reset; ``event`` carries the scene to draw."""


@hookspec
def skillforge_step(run: RunContext, record: StepRecord) -> None:
    """One env step happened: action, reward, success, body poses and camera images."""


@hookspec
def skillforge_episode_end(run: RunContext, event: EpisodeEnd) -> None:
    """An episode ended (terminated or truncated) with its return, length and success."""


@hookspec
def skillforge_skill_start(run: RunContext, event: SkillStart) -> None:
    """A skill begins executing; ``event.path`` locates it inside a composition."""


@hookspec
def skillforge_skill_end(run: RunContext, event: SkillEnd) -> None:
    """A skill ended with an outcome (success, failure, timeout) and a reason."""


@hookspec(firstresult=True)
def skillforge_load_policy(source: str, device: str) -> Any:
    """Turn ``source`` (a run directory, a checkpoint file, ``pretrained:NAME``...) into a policy.

    Return None when the source is not yours. A policy has ``act(obs: dict[str, np.ndarray]) ->
    np.ndarray`` over a batch (leading dimension = number of envs), deterministic, and a ``config``
    attribute: the resolved config dict of the run that trained it (or None). A model that is judged
    otherwise (a context translator) may instead implement ``skillforge.evaluation.EvaluatesItself``:
    ``skillforge eval`` then calls its ``evaluate``.
    """


@hookspec
def skillforge_training_log(run: RunContext, event: TrainingLog) -> None:
    """A learner that trains on data rather than episodes reports its curves and sample pictures here."""
