"""Running a skill tree on a task env, one control period at a time, with every skill traced as a span."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from skillforge.errors import SkillError
from skillforge.hooks import NO_HOOKS, Hooks
from skillforge.runs import RunContext
from skillforge.skills.base import Outcome, SkillResult
from skillforge.skills.composite import Condition, Fallback, Leaf, Node, NodeResult, RepeatUntil, Retry, Sequence
from skillforge.tracing.events import SkillEnd, SkillStart
from skillforge.tracing.traced_env import TracedEnv

CONTROL_ACTION = ("target_x", "target_y", "target_z", "target_yaw", "gripper_closed")  # a control period's "action"


class SkillExecutor:
    """Executes trees on ``env`` (a :class:`TracedEnv` when traced); skills act only through this object."""

    def __init__(self, env, run: RunContext | None = None) -> None:
        self.env = env
        self.task = env.unwrapped
        self.run_ctx = run
        self.steps = 0  # control periods since this executor was made
        self.last_obs: Any = None
        self.last_info: dict[str, Any] = {}
        self.episode_over = False  # the task's own episode ended (a policy skill ran it to the end)
        self.blackboard: dict[str, Any] = {}  # what skills tell later skills (e.g. the grasped object)

    # ---- what skills call -----------------------------------------------------------------
    def control(self, target_pos: np.ndarray, yaw: float | None = None, gripper_closed: bool | None = None) -> None:
        """One control period toward a TCP target; traced as a step whose action is (x, y, z, yaw, gripper)."""
        self.task.control_step(target_pos, yaw, gripper_closed)
        self.last_obs = self.task.observe()
        quantities = self.task.last_quantities = self.task.quantities()  # once per control period, as in a step
        reward = self.task.reward(quantities, self.last_obs)
        self.last_info = {"success": bool(quantities["success"]), "quantities": quantities}
        grip = np.nan if gripper_closed is None else float(gripper_closed)
        action = np.array([*np.asarray(target_pos, float), np.nan if yaw is None else yaw, grip])
        if isinstance(self.env, TracedEnv):
            self.env.record_step(action, float(reward), False, False, self.last_info, action_names=CONTROL_ACTION)
        self.steps += 1

    def act(self, action: np.ndarray) -> None:
        """One control period with an action of the task's own space that is not an episode step (a scripted
        skill's, the task's expert's): the task's step count and time limit do not move; traced like ``control``."""
        space = self.task.action_space
        action = np.asarray(action, dtype=float)
        if action.shape != space.shape or not np.all(np.isfinite(action)):
            raise SkillError(f"act(): action {action.tolist()} must be {space.shape[0]} finite numbers")
        action = np.clip(action, space.low, space.high)
        self.task.apply_action(action)
        self.last_obs = self.task.observe()
        quantities = self.task.last_quantities = self.task.quantities()
        reward = self.task.reward(quantities, self.last_obs)
        self.last_info = {"success": bool(quantities["success"]), "quantities": quantities}
        if isinstance(self.env, TracedEnv):
            self.env.record_step(action, float(reward), False, False, self.last_info)
        self.steps += 1

    def env_step(self, action: np.ndarray):
        """One step of the task's own action space (what a learned policy outputs)."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.last_obs, self.last_info = obs, info
        self.episode_over = bool(terminated or truncated)
        self.steps += 1
        return obs, reward, terminated, truncated, info

    def observe(self) -> Any:
        if self.last_obs is None:
            self.last_obs = self.task.observe()
        return self.last_obs

    def tcp(self) -> np.ndarray:
        return self.task.tcp_pos()

    # ---- running trees -------------------------------------------------------------------
    def run(self, node: Node | Condition, path: str = "") -> NodeResult:
        path = f"{path}/{_label(node)}" if path else _label(node)
        started_step, started_s = self._global_step(), time.perf_counter()
        self._hooks.skill_start(self.run_ctx, SkillStart(skill=node.name, path=path, global_step=started_step,
                                             params=node.skill.params() if isinstance(node, Leaf) else
                                             {"expression": node.describe()}))
        before = self.steps
        outcome = self._dispatch(node, path)
        steps = self.steps - before
        self._hooks.skill_end(self.run_ctx, SkillEnd(
            skill=node.name, path=path, global_step=self._global_step(), outcome=outcome.result.outcome.value,
            reason=outcome.result.reason, duration_steps=steps,
            duration_s=steps * self.task.control_dt or time.perf_counter() - started_s))
        outcome.steps = steps
        return outcome

    def _dispatch(self, node: Node | Condition, path: str) -> NodeResult:
        if isinstance(node, Leaf):
            return NodeResult(self._run_leaf(node))
        if isinstance(node, Condition):
            return NodeResult(self._check(node))
        if isinstance(node, Sequence):
            done: list[NodeResult] = []
            for i, child in enumerate(node.children):
                done.append(self.run(child, f"{path}/{i}"))
                if not done[-1].result.ok:
                    r = done[-1].result
                    return NodeResult(SkillResult(Outcome.FAILURE, f"{child.name} (step {i + 1}) {r.outcome}: {r.reason}"),
                                      children=done)
            return NodeResult(SkillResult(Outcome.SUCCESS, f"all {len(done)} steps succeeded"), children=done)
        if isinstance(node, Fallback):
            done = []
            for i, child in enumerate(node.children):
                done.append(self.run(child, f"{path}/{i}"))
                if done[-1].result.ok:
                    return NodeResult(SkillResult(Outcome.SUCCESS, f"alternative {i + 1} ({child.name}) succeeded"),
                                      children=done)
            return NodeResult(SkillResult(Outcome.FAILURE, f"all {len(done)} alternatives failed; last: "
                                          f"{done[-1].result.reason}"), children=done)
        if isinstance(node, Retry):
            done = []
            for attempt in range(node.attempts):
                done.append(self.run(node.child, f"{path}/try{attempt + 1}"))
                if done[-1].result.ok:
                    return NodeResult(SkillResult(Outcome.SUCCESS, f"succeeded on attempt {attempt + 1}"), children=done)
            return NodeResult(SkillResult(Outcome.FAILURE, f"failed {node.attempts} attempts; last: "
                                          f"{done[-1].result.reason}"), children=done)
        if isinstance(node, RepeatUntil):
            done = []
            for round_ in range(node.max_rounds):
                done.append(self.run(node.child, f"{path}/round{round_ + 1}"))
                done.append(self.run(node.until, f"{path}/until{round_ + 1}"))
                if done[-1].result.ok:
                    return NodeResult(SkillResult(Outcome.SUCCESS, f"condition met after {round_ + 1} round(s)"),
                                      children=done)
            return NodeResult(SkillResult(Outcome.TIMEOUT, f"condition not met in {node.max_rounds} rounds"),
                              children=done)
        raise TypeError(f"not a skill node: {node!r}")

    def _check(self, condition: Condition) -> SkillResult:
        quantities = self.task.quantities()
        if condition.quantity not in quantities:
            raise SkillError(f"until={condition.describe()}: task quantities are {', '.join(sorted(quantities))}; "
                             "name one of them, or a skill")
        held = condition.holds(quantities)
        value = quantities[condition.quantity]
        return SkillResult(Outcome.SUCCESS if held else Outcome.FAILURE, f"{condition.quantity} = {value}")

    def _run_leaf(self, leaf: Leaf) -> SkillResult:
        skill = leaf.skill
        reason = skill.check_start(self)
        if reason:
            return SkillResult(Outcome.FAILURE, f"cannot start: {reason}")
        skill.begin(self)
        for _ in range(skill.config.max_steps):
            result = skill.finished(self)
            if result is not None:
                return result
            skill.step(self)
        return skill.finished(self) or SkillResult(Outcome.TIMEOUT, f"not done after {skill.config.max_steps} steps")

    def _global_step(self) -> int:
        return self.env.global_step if isinstance(self.env, TracedEnv) else self.steps

    @property
    def _hooks(self) -> Hooks:
        return self.run_ctx.hooks if self.run_ctx is not None else NO_HOOKS


def _label(node: Node) -> str:
    return node.name
