"""How much of the grasp expert's action a student can learn from its observations, per action dimension.

A look, in minutes, at whether a change to the task or the model makes the expert learnable, before an
hour-long run. It collects expert-labelled steps under a run config (each episode executes the expert's
action with a probability drawn per episode and the expert's action plus Gaussian noise otherwise, so
the states spread like DAgger's), fits a freshly built actor of that config by mean squared error
(the learner's own actor class and dagger's fit: its image shift, learning rate, minibatch
size and gradient clip), and prints per action dimension the held-out R^2 (1 - MSE / label variance) on new
random objects, on the six test tools and on each of them. R^2 near 0: the student learns nothing of that dimension.
Run:

    python benchmarks/imitation_probe.py [--config examples/grasp_tools.yaml] [--set task.KEY=VALUE]
        [--train-set task.KEY=VALUE] [--json]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

ACTION_NAMES = {3: ("dx", "dy", "dyaw"), 5: ("dx", "dy", "dz", "dyaw", "close")}  # auto_descend true / false


def collect(env, episodes: int, seed: int, noise: float,
            one_each: list[str] | None) -> tuple[dict, np.ndarray, np.ndarray]:
    """Observations, expert labels and the object's name per step of ``episodes`` episodes (``one_each``: these
    objects in turn, alone)."""
    from skillforge.tasks.grasp.expert import expert_action



    task, rng = env.unwrapped, np.random.default_rng(seed)
    rows, labels, names = [], [], []
    for episode in range(episodes):
        name = one_each[episode % len(one_each)] if one_each else "random"
        options = {"objects": [name], "distractors": 0} if one_each else None
        obs, _ = env.reset(seed=seed + episode, options=options)
        beta = rng.random()
        while True:
            label = expert_action(task)
            rows.append(obs)
            labels.append(label)
            names.append(name)
            noisy = np.clip(label + rng.normal(0.0, noise, label.shape), -1.0, 1.0)
            obs, _, terminated, truncated, _ = env.step((label if rng.random() < beta else noisy).astype(np.float32))
            if terminated or truncated:
                break
    return ({key: np.stack([row[key] for row in rows]) for key in rows[0]}, np.asarray(labels, np.float32),
            np.asarray(names))


def r_squared(actor, layout, obs: dict, labels: np.ndarray) -> list[float]:
    import torch

    with torch.no_grad():
        chunks = [actor(layout.to_tensordict({k: v[i:i + 512] for k, v in obs.items()}, "cpu"))
                  for i in range(0, len(labels), 512)]
    predicted = np.clip(torch.cat(chunks).numpy(), -1.0, 1.0)
    mse = ((predicted - labels) ** 2).mean(axis=0)
    return [round(float(v), 3) for v in 1.0 - mse / labels.var(axis=0)]


def probe(config: str, overrides: tuple[str, ...], episodes: int, updates: int, seed: int, noise: float,
          train_overrides: tuple[str, ...] = ()) -> dict:
    import torch

    from skillforge.config import compose
    from skillforge.env_factory import EnvFactory
    from skillforge.plugin_manager import load_plugins
    from skillforge.plugins.learners.dagger.imitation import DemonstrationSet, fit_actor
    from skillforge.plugins.learners.policies.networks import actor_model
    from skillforge.plugins.learners.policies.observations import ObservationLayout
    from skillforge.plugins.learners.policies.policy import build_actor
    from skillforge.tasks.grasp.objects.tools import TEST_TOOLS

    torch.manual_seed(seed)
    registry = load_plugins().registry
    resolved = compose(registry, [f"config={config}", "task.objects=random", *overrides, *train_overrides])
    env = EnvFactory(resolved.to_dict())(0)
    layout = ObservationLayout.from_space(env.observation_space)
    train_obs, train_labels, _ = collect(env, episodes, seed, noise, None)
    heldout_obs, heldout_labels, _ = collect(env, episodes // 2, seed + 100_000, noise, None)
    env.close()
    env = EnvFactory(compose(registry, [f"config={config}", *overrides, "task.objects=tools"]).to_dict())(0)
    tool_obs, tool_labels, tool_names = collect(env, 20 * len(TEST_TOOLS), seed + 200_000, noise, list(TEST_TOOLS))
    env.close()

    learner, num_actions = resolved.learner, train_labels.shape[1]  # a learner=dagger config
    actor = build_actor(actor_model(learner.actor, layout, num_actions), layout, "cpu")
    data = DemonstrationSet(layout, num_actions, len(train_labels), learner.shift)
    data.add(train_obs, train_labels)
    with torch.no_grad():
        actor.update_normalization(layout.to_tensordict(train_obs, "cpu"))
    optimizer = torch.optim.Adam([p for p in actor.parameters() if p.requires_grad], lr=learner.learning_rate)
    fit_actor(actor, optimizer, data, updates, learner.batch_size, np.random.default_rng(seed), "cpu")
    return {"config": config, "overrides": list(overrides), "train_overrides": list(train_overrides),
            "train_steps": len(train_labels), "updates": updates,
            "actions": list(ACTION_NAMES.get(num_actions, range(num_actions))),
            "r2_train": r_squared(actor, layout, train_obs, train_labels),
            "r2_heldout_random": r_squared(actor, layout, heldout_obs, heldout_labels),
            "r2_tools": r_squared(actor, layout, tool_obs, tool_labels),
            "r2_per_tool": {name: r_squared(actor, layout, {k: v[tool_names == name] for k, v in tool_obs.items()},
                                            tool_labels[tool_names == name]) for name in TEST_TOOLS}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="examples/grasp_tools.yaml", help="the run config whose task and actor to probe")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="an override on top of the config, e.g. task.start.yaw_range=0 (repeatable)")
    parser.add_argument("--train-set", action="append", default=[], metavar="KEY=VALUE",
                        help="an override for the training episodes only, e.g. task.cameras.randomize=true (repeatable)")
    parser.add_argument("--episodes", type=int, default=600, help="training episodes (held-out random: half)")
    parser.add_argument("--updates", type=int, default=1200)
    parser.add_argument("--noise", type=float, default=0.6, help="std of the noise on the non-expert steps")
    parser.add_argument("--seed", type=int, default=30_000)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    import torch

    torch.set_num_threads(1)
    result = probe(args.config, tuple(args.set), args.episodes, args.updates, args.seed, args.noise,
                   tuple(args.train_set))
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"{args.config} {' '.join(args.set)} (training only: {' '.join(args.train_set)}): "
          f"{result['train_steps']} steps, {result['updates']} updates")
    print("| R^2 | " + " | ".join(result["actions"]) + " |")
    print("|---|" + "---|" * len(result["actions"]))
    for key in ("r2_train", "r2_heldout_random", "r2_tools"):
        print(f"| {key[3:]} | " + " | ".join(f"{v:.2f}" for v in result[key]) + " |")
    for name, values in result["r2_per_tool"].items():
        print(f"| {name} | " + " | ".join(f"{v:.2f}" for v in values) + " |")


if __name__ == "__main__":
    main()
