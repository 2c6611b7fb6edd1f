"""Registers the ``ppo`` learner and loads its policies (``skillforge_load_policy``).

Kept free of torch imports: every env worker loads the plugins, and a worker never needs torch.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from skillforge.errors import CheckpointError
from skillforge.hooks import hookimpl

PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"
PRETRAINED_PREFIX = "pretrained:"
LEARNER_NAME = "ppo"


def make_ppo(config: Any) -> Any:
    from skillforge.plugins.learners.ppo.learner import PPOLearner

    return PPOLearner(config)


@hookimpl
def skillforge_register_learners(registrar) -> None:
    from skillforge.plugins.learners.ppo.config import PPOConfig

    registrar.add(LEARNER_NAME, make_ppo, PPOConfig,
                  "PPO from rsl-rl: CNN actor-critic on env worker processes, checkpoints, torchrun scale-out",
                  shorthands={"resume": "resume"})


@hookimpl
def skillforge_load_policy(source: str, device: str) -> Any:
    """A ppo run directory, a ppo checkpoint file or ``pretrained:NAME``; None for anything else."""
    path = checkpoint_for(source)
    if path is None:
        return None
    from skillforge.plugins.learners.ppo.policy import load_policy

    return load_policy(path, device)


def checkpoint_for(source: str, pretrained_dir: Path | None = None) -> Path | None:
    """The checkpoint file ``source`` names if it is ours, else None (other learners may claim it)."""
    if source.startswith(PRETRAINED_PREFIX):
        path = pretrained_path(source, pretrained_dir)
        return path if path.is_file() else None
    path = Path(source)
    if path.is_dir():
        if _run_learner(path) != LEARNER_NAME:
            return None
        latest = path / "checkpoints" / "latest.pt"
        if not latest.is_file():
            raise CheckpointError(f"run {path} has no checkpoints/latest.pt; it ended before its first checkpoint "
                                  "(pass a checkpoints/model_<N>.pt file, or train longer)")
        return latest
    if path.suffix == ".pt" and path.is_file():
        owner = _run_learner(path.parent.parent)  # <run>/checkpoints/<file>.pt
        return path if owner in (None, LEARNER_NAME) else None
    return None


def pretrained_path(source: str, pretrained_dir: Path | None = None) -> Path:
    """Where ``pretrained:NAME`` would live (it may not exist): ``NAME.pt`` in the package's pretrained folder."""
    return (pretrained_dir or PRETRAINED_DIR) / f"{source.removeprefix(PRETRAINED_PREFIX)}.pt"


def _run_learner(run_dir: Path) -> str | None:
    """The learner a run directory's config.yaml names, or None when there is none to read."""
    try:
        data = yaml.safe_load((run_dir / "config.yaml").read_text())
        return data["select"]["learner"]
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return None
