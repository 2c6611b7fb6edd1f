import os
import tempfile

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
# what skillforge caches on disk (the tile task's planned starts) goes to a fresh folder, not the user's cache
os.environ.setdefault("SKILLFORGE_CACHE_DIR", tempfile.mkdtemp(prefix="skillforge-test-cache-"))


import json
from pathlib import Path

import numpy as np
import pytest

# A ppo run small enough for a test: reach, two worker envs, 16 steps an iteration.
TINY_PPO = ["task=reach", "learner=ppo", "learner.num_envs=2", "learner.rollout_steps=16",
            "learner.algorithm.minibatch_size=8", "learner.algorithm.num_epochs=2", "learner.eval_episodes=1",
            "learner.progress=false", "task.max_steps=6", "seed=3"]


def run_cli(capsys, *args) -> Path:
    """``skillforge run ARGS`` in this process; the run directory it printed last."""
    from skillforge.cli import main

    assert main(["run", *args]) == 0
    return Path(capsys.readouterr().out.strip().splitlines()[-1])


def metric_rows(run_dir: Path) -> list[dict]:
    rows = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
    return [r for r in rows if "iteration" in r]


def reach_obs(batch: int = 3) -> dict[str, np.ndarray]:
    import gymnasium

    import skillforge  # noqa: F401 - registers the gymnasium ids

    env = gymnasium.make("skillforge/Reach-v0")
    frames = [env.reset(seed=s)[0] for s in range(batch)]
    env.close()
    return {k: np.stack([f[k] for f in frames]) for k in frames[0]}


@pytest.fixture(scope="session")
def ppo_run(tmp_path_factory) -> Path:
    """Three ppo iterations on reach, checkpoints at 2 and 3."""
    from skillforge.config import compose
    from skillforge.plugin_manager import load_plugins
    from skillforge.runner import Run

    root = tmp_path_factory.mktemp("runs")
    plugins = load_plugins()
    cfg = compose(plugins.registry, [*TINY_PPO, "learner.max_iterations=3", "learner.save_every=2", f"run.root={root}"])
    return Run(cfg, plugins).execute()
