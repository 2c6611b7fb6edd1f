"""Which image encoder learns the grasp expert's actions from pixels, and does a random shift help?

Collects ``--samples`` (observation, expert action) pairs on the grasp task (one random object, half
the executed actions the expert's, half uniform random, as a DAgger set would hold), keeps the last
``--validation`` for validation, then fits each variant's actor (the ppo learner's own model configs)
by minibatch MSE and prints the validation error per action dimension every ``--report`` steps,
against the labels' variance (what predicting the mean scores), and the error on as many training
samples (a training error far below the validation error is memorization). ``--task`` overrides
pick the camera, e.g. the recipe's ``task.cameras.distance=0.66 task.cameras.elevation=62``. Run:

    python benchmarks/bench_encoders.py [--samples 40000] [--steps 1500] [--json] [--task KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import time

import numpy as np

KEYPOINTS = {"image_encoder": "keypoints", "cnn_kernels": (8, 3, 3), "cnn_strides": (4, 1, 1)}
VARIANTS = {  # name: (learner.actor overrides of the default actor, random image shift in px of each minibatch)
    "flatten 8-4-3 / 4-2-1 (default actor)": ({}, 0),
    "keypoints 8-3-3 / 4-1-1": (KEYPOINTS, 0),
    "keypoints 8-3-3 / 4-1-1, shift 4 px": (KEYPOINTS, 4),
}


def collect(job: tuple[int, int, list[str]]) -> dict[str, np.ndarray]:
    """``count`` labelled observations from episodes seeded from ``seed``."""
    seed, count, task_overrides = job
    from skillforge.config import compose
    from skillforge.env_factory import build_env
    from skillforge.plugin_manager import load_plugins

    registry = load_plugins().registry
    env = build_env(compose(registry, ["task=grasp", "task.objects.count=1", *task_overrides], need_learner=False))
    task, rng = env.unwrapped, np.random.default_rng(seed)
    rows: dict[str, list] = {"image": [], "proprio": [], "privileged": [], "label": []}
    obs, _ = env.reset(seed=seed)
    episode = 0
    while len(rows["label"]) < count:
        label = task.expert_action()
        for key in ("image", "proprio", "privileged"):
            rows[key].append(obs[key])
        rows["label"].append(label)
        action = label if rng.random() < 0.5 else rng.uniform(-1, 1, label.shape).astype(np.float32)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            episode += 1
            obs, _ = env.reset(seed=seed + episode)
    env.close()
    return {k: np.asarray(v) for k, v in rows.items()}


def fit(name: str, overrides: dict, shift: int, data: dict[str, np.ndarray], validation: int, steps: int,
        report: int, batch: int, seed: int) -> dict:
    import gymnasium
    import torch
    from rsl_rl.utils import resolve_class

    from skillforge.plugins.learners.dagger.imitation import random_shift
    from skillforge.plugins.learners.policies.config import ActorConfig
    from skillforge.plugins.learners.policies.networks import actor_model
    from skillforge.plugins.learners.policies.observations import ObservationLayout

    torch.manual_seed(seed)
    space = gymnasium.spaces.Dict({k: gymnasium.spaces.Box(-np.inf, np.inf, data[k].shape[1:], data[k].dtype)
                                   if k != "image" else gymnasium.spaces.Box(0, 255, data[k].shape[1:], np.uint8)
                                   for k in ("image", "proprio", "privileged")})
    layout = ObservationLayout.from_space(space)
    actor_cfg = ActorConfig(**{k: list(v) if isinstance(v, tuple) else v for k, v in overrides.items()})
    cfg = actor_model(actor_cfg, layout, data["label"].shape[1])
    actor_class, kwargs = resolve_class(cfg["actor"])
    n = len(data["label"])
    train, valid = np.arange(n - validation), np.arange(n - validation, n)
    rng = np.random.default_rng(seed)

    def batch_of(rows, augment=False):
        obs = {k: data[k][rows] for k in ("image", "proprio", "privileged")}
        if augment:
            obs["image"] = random_shift(obs["image"], shift, rng)
        return layout.to_tensordict(obs)

    actor = actor_class(batch_of(train[:2]), cfg["obs_groups"], "actor", data["label"].shape[1], **kwargs)
    actor.update_normalization(batch_of(train[:5000]))
    optimizer = torch.optim.Adam(actor.parameters(), lr=1e-3)
    seen = train[:validation]  # as many training samples as validation ones, unshifted
    val_obs, val_labels = batch_of(valid), torch.from_numpy(data["label"][valid])
    seen_obs, seen_labels = batch_of(seen), torch.from_numpy(data["label"][seen])
    curve, started = [], time.perf_counter()
    for step in range(steps + 1):
        if step % report == 0:
            with torch.no_grad():
                error = ((actor(val_obs) - val_labels) ** 2).mean(0).numpy()
                train_error = ((actor(seen_obs) - seen_labels) ** 2).mean(0).numpy()
            curve.append({"step": step, "val_mse": [round(float(e), 4) for e in error],
                          "train_mse": [round(float(e), 4) for e in train_error],
                          "seconds": round(time.perf_counter() - started, 1)})
            print(f"{name:40s} step {step:5d}  mse per action: validation {np.round(error, 3)}  "
                  f"training {np.round(train_error, 3)}", flush=True)
        if step == steps:
            break
        rows = rng.choice(train, batch)
        loss = torch.nn.functional.mse_loss(actor(batch_of(rows, augment=True)), torch.from_numpy(data["label"][rows]))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    return {"encoder": name, "curve": curve, "ms_per_step": 1000 * curve[-1]["seconds"] / max(steps, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=40000)
    parser.add_argument("--validation", type=int, default=4000)
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--report", type=int, default=250)
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--task", nargs="*", default=[], metavar="KEY=VALUE", help="task overrides, e.g. the camera")
    args = parser.parse_args()

    per_worker = -(-args.samples // args.workers)
    jobs = [(args.seed * 1_000_000 + 100_000 * k, per_worker, args.task) for k in range(args.workers)]
    started = time.perf_counter()
    with mp.get_context("spawn").Pool(args.workers) as pool:
        parts = pool.map(collect, jobs)
    data = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    print(f"collected {len(data['label'])} labelled observations in {time.perf_counter() - started:.0f} s; "
          f"label variance {np.round(data['label'][-args.validation:].var(0), 3)}", flush=True)
    import torch

    torch.set_num_threads(args.workers)
    results = [fit(name, overrides, shift, data, args.validation, args.steps, args.report, args.batch, args.seed)
               for name, (overrides, shift) in VARIANTS.items()]
    if args.json:
        print(json.dumps({"samples": len(data["label"]), "task": args.task, "label_variance":
                          [round(float(v), 4) for v in data["label"][-args.validation:].var(0)],
                          "results": results}, indent=2))


if __name__ == "__main__":
    main()
