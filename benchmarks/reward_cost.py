"""What a learned reward costs beside an env step: the issue's budget is 25 % of the step.

The same seeds and actions are stepped with each reward in the learned tile segment, with torch on one thread as
in the learners' env workers. Two measures, each the median over ``--repeats`` interleaved rounds (this machine is
noisy): the reward's own time inside the steps (``env.reward``, timed in place, and the tile task's robot mask
render where the reward masks the robot's pixels: it is made for that reward alone) over the rest of those steps,
which does not depend on another env's timing, and the same as a share of the whole step (the issue's measure); and, as before, (step with it - step with tile_oracle) / step with
tile_oracle, which does and moves by tens of percent between runs here. The episode start (one translation of
every demonstration frame, then cached per context) is reported apart.

The rows "scored in the learner" are ``learner.batch_rewards=true``: ``--envs`` envs pay
0 a step (``LearnerScoredReward``) and the learner's process scores their frames of each step in one batch
(``TrackingBatch.flush``, timed); the share is that time over the envs' steps. ``--vector`` also steps the
training envs themselves (``--envs`` worker processes, as a PPO run collects) with the reward in the workers, in
the learner in lock step and in the learner while the workers step (``learner.late_rewards``), and with no learned
reward: env steps per second of each, and the reward's share of a step's wall time against the last.

    python benchmarks/reward_cost.py --steps 80 --episodes 3 --repeats 5
    python benchmarks/reward_cost.py --steps 80 --episodes 2 --repeats 3 --vector --envs 8
    python benchmarks/reward_cost.py --steps 80 --episodes 2 --repeats 3 --vector-only --envs 1
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from skillforge.plugins.learners.policies.workers import SCORED_STEP_KEY, LearnerScoredReward
from skillforge.testing import make_env

RECIPE = "examples/tile_install.yaml"
TRANSLATOR = ["reward.translator=pretrained:tile-translator", "reward.from_stroke=thread"]
REWARDS = {  # label: the reward's overrides
    "tile_oracle": ["reward=tile_oracle"],
    "feature_tracking": ["reward=feature_tracking", *TRANSLATOR],
    "image_tracking": ["reward=image_tracking", *TRANSLATOR],
    "lfd": ["reward=lfd", *TRANSLATOR, "reward.image_weight=0.1"],
    "lfd, timing=nearest": ["reward=lfd", *TRANSLATOR, "reward.image_weight=0.005", "reward.timing=nearest",
                            "reward.difference=true"],
    # the shipped recipe's reward as it trains (its open grid's translator, the robot's pixels masked, the goal
    # term; one view): the robot mask's render is made for this reward alone, so it is counted as its cost
    RECIPE: ["config=examples/tile_install.yaml", "task.views.names=[bottom]"],
}
SEGMENT = ["task.start=under_cell", "task.release=at_end", "task.context_pool=4"]


class RewardClock:
    """Times every call of an env's ``reward`` in place (the step calls it once, with the step's observation), and
    of the tile task's robot mask render where the reward reads it (``reward.robot_pixels=masked``)."""

    def __init__(self, env) -> None:
        self.seconds = 0.0  # both
        self.mask_seconds = 0.0  # the mask's render alone
        base = env.unwrapped
        base.reward = self._timed(base.reward, mask=False)
        if getattr(getattr(base.reward_fn, "config", None), "robot_pixels", "") == "masked":
            front = base.renderer.front_pass(base.view)  # the robot's depth pass (the colour pass is the step's)
            front.shown = self._timed(front.shown, mask=True)

    def _timed(self, inner, mask: bool):
        def timed(*args, **kwargs):
            t = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - t
                if mask:
                    self.mask_seconds += time.perf_counter() - t
        return timed


def time_round(env, episodes: int, steps: int, clock: RewardClock) -> tuple[float, float, float, float]:
    """Median seconds per step and per reset over ``episodes`` episodes of random actions, the reward's share
    of the steps' time (its seconds inside them over the rest) and its mask's part of that share."""
    step_times, reset_times = [], []
    in_steps, masks = 0.0, clock.mask_seconds
    rng = np.random.default_rng(0)
    for k in range(episodes):
        t = time.perf_counter()
        env.reset(seed=k)
        reset_times.append(time.perf_counter() - t)
        for _ in range(steps):
            action = rng.uniform(-1, 1, 7).astype(np.float32)
            before = clock.seconds
            t = time.perf_counter()
            env.step(action)
            step_times.append(time.perf_counter() - t)
            in_steps += clock.seconds - before
    total = float(np.sum(step_times))
    rest = max(total - in_steps, 1e-12)
    return (float(np.median(step_times)), float(np.median(reset_times)), in_steps / rest,
            (clock.mask_seconds - masks) / rest)


def time_learner_round(envs: list, batch, episodes: int, steps: int, seed: int) -> float:
    """``batch``'s flush time over the ``envs``' step time (they pay 0), ``episodes`` episodes of random actions."""
    rng = np.random.default_rng(seed)
    stepping = scoring = 0.0
    for k in range(episodes):
        for i, env in enumerate(envs):
            obs, _ = env.reset(seed=k * len(envs) + i)
            batch.start(i, *env.reward_context(), obs)
        batch.flush()
        for _ in range(steps):
            for i, env in enumerate(envs):
                t = time.perf_counter()
                obs, _, _, _, info = env.step(rng.uniform(-1, 1, 7).astype(np.float32))
                stepping += time.perf_counter() - t
                batch.score(i, obs, info[SCORED_STEP_KEY])
            t = time.perf_counter()
            batch.flush()
            scoring += time.perf_counter() - t
    return scoring / stepping


def learner_rows(args: argparse.Namespace) -> None:
    print(f"\n| reward, scored in the learner ({args.envs} envs a batch) | its time over the envs' steps |")
    print("|---|---|")
    for name, extra in REWARDS.items():
        if name == "tile_oracle":
            continue
        built = [make_env("tile", *SEGMENT, f"task.max_steps={args.steps}", *extra) for _ in range(args.envs)]
        batch = built[0].unwrapped.reward_fn.batch_scorer(args.envs)
        envs = [LearnerScoredReward(env) for env in built]
        time_learner_round(envs, batch, 1, 1, 0)  # plan the pooled contexts and translate their goals once
        shares = [time_learner_round(envs, batch, args.episodes, args.steps, r) for r in range(args.repeats)]
        print(f"| {name} | {np.median(shares) * 100:.1f} % (rounds {min(shares) * 100:.1f}-"
              f"{max(shares) * 100:.1f} %) |")


def vector_rows(args: argparse.Namespace) -> None:
    """Env steps per second of the example's training envs in ``--envs`` worker processes, its reward scored in the
    workers, in the learner in lock step, or in the learner while the workers simulate the next step
    (``learner.late_rewards``), beside the same envs with no learned reward (tile_oracle, no robot mask): the
    reward's share of a step's wall time is then 1 - its rate over that one."""
    from skillforge.config import compose
    from skillforge.env_factory import EnvFactory, build_env
    from skillforge.plugin_manager import load_plugins
    from skillforge.plugins.learners.policies.observations import ObservationLayout
    from skillforge.plugins.learners.policies.vec_env import TrainingEnvs
    from skillforge.plugins.learners.policies.workers import make_vector_env

    registry = load_plugins().registry
    base = ["task=tile", *SEGMENT, f"task.max_steps={args.steps}", *REWARDS[RECIPE]]
    config = compose(registry, base, need_learner=False)
    plain = compose(registry, [*base, "reward=tile_oracle", "task.views.robot_mask=false"], need_learner=False)
    reward = build_env(config).unwrapped.reward_fn
    modes = {  # label: (config, scored in the learner, a step late)
        "no learned reward (tile_oracle, no robot mask)": (plain, False, False),
        "in the workers": (config, False, False),
        "in the learner, lock step (learner.batch_rewards)": (config, True, False),
        "in the learner while the workers step (learner.late_rewards)": (config, True, True),
    }
    rates: dict[str, list[float]] = {label: [] for label in modes}
    for r in range(args.repeats + 1):  # round 0 warms the caches (plans, goals) and is not counted
        for label, (mode_config, here, late) in modes.items():
            vector = make_vector_env(EnvFactory(mode_config.to_dict()), list(range(args.envs)),
                                     learner_scored_reward=here)
            envs = TrainingEnvs(vector, ObservationLayout.from_space(vector.single_observation_space),
                                seeds=[1000 * r + i for i in range(args.envs)], max_episode_length=args.steps,
                                reward_batch=reward.batch_scorer(args.envs) if here else None, late_rewards=late)
            rng = np.random.default_rng(r)
            count = args.episodes * args.steps
            t = time.perf_counter()
            for _ in range(count):
                envs.step(torch.as_tensor(rng.uniform(-1, 1, (args.envs, 7)), dtype=torch.float32))
            envs.settle()
            seconds = time.perf_counter() - t
            envs.close()
            if r:
                rates[label].append(count * args.envs / seconds)
    plain_rate = float(np.median(rates[next(iter(modes))]))
    print(f"\n| reward of {RECIPE}, {args.envs} worker processes | env steps / s (median) | its share of a step's "
          "wall time | rounds |")
    print("|---|---|---|---|")
    for label, values in rates.items():
        rate = float(np.median(values))
        share = "–" if label == next(iter(modes)) else f"{(1 - rate / plain_rate) * 100:.1f} %"
        print(f"| {label} | {rate:.1f} | {share} | {', '.join(f'{v:.1f}' for v in values)} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=80)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--envs", type=int, default=4, help="envs a batch (the example's learner.num_envs)")
    parser.add_argument("--vector", action="store_true", help="also step the training envs in worker processes")
    parser.add_argument("--vector-only", action="store_true", help="only the --vector rows")
    args = parser.parse_args()
    torch.set_num_threads(1)  # as in the learners' env workers (plugins/learners/policies/workers.py)
    if args.vector_only:
        vector_rows(args)
        return
    envs = {name: make_env("tile", *SEGMENT, f"task.max_steps={args.steps}", *extra)
            for name, extra in REWARDS.items()}
    clocks = {name: RewardClock(env) for name, env in envs.items()}
    for name, env in envs.items():  # plan the pooled contexts and translate their goals once
        time_round(env, 4, 1, clocks[name])
    rounds: dict[str, list[tuple[float, float, float, float]]] = {name: [] for name in envs}
    for _ in range(args.repeats):
        for name, env in envs.items():
            rounds[name].append(time_round(env, args.episodes, args.steps, clocks[name]))
    base = [values[0] for values in rounds["tile_oracle"]]
    print("| reward | step (ms, median) | reward's time over the rest of its steps | of it the robot mask's render "
          "| share of a whole step | step against tile_oracle's | reset (ms, median, cached goals) |")
    print("|---|---|---|---|---|---|---|")
    for name, values in rounds.items():
        steps, resets, shares, masks = (np.array(column) for column in zip(*values, strict=True))
        against = float(np.median((steps - np.array(base)) / base))
        inside = float(np.median(shares))
        print(f"| {name} | {np.median(steps) * 1000:.2f} | {inside * 100:.1f} % | {np.median(masks) * 100:.1f} % "
              f"| {inside / (1 + inside) * 100:.1f} % | {against * 100:+.1f} % | {np.median(resets) * 1000:.1f} |")
    learner_rows(args)
    if args.vector:
        vector_rows(args)


if __name__ == "__main__":
    main()
