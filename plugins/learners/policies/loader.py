"""The ``skillforge_load_policy`` hook for policy files: run directories, ``.pt`` files and ``pretrained:NAME``.

Kept free of torch at import: every env worker loads the plugins, and a worker never needs torch.
A source that is not one of ours (another learner's run, another format) gets None, so other
plugins may claim it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from skillforge.hooks import hookimpl

PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"
PRETRAINED_PREFIX = "pretrained:"


def pretrained_path(source: str, pretrained_dir: Path | None = None) -> Path:
    """Where ``pretrained:NAME`` would live (it may not exist): ``NAME.pt`` in this package's pretrained folder."""
    return (pretrained_dir or PRETRAINED_DIR) / f"{source.removeprefix(PRETRAINED_PREFIX)}.pt"


def shipped_names(pretrained_dir: Path | None = None) -> list[str]:
    return sorted(p.stem for p in (pretrained_dir or PRETRAINED_DIR).glob("*.pt"))


def candidate_file(source: str, pretrained_dir: Path | None = None, checkpoint: str = "latest.pt") -> Path | None:
    """The file ``source`` names if it could be ours: a shipped name, a run's ``checkpoints/<checkpoint>``, a .pt.
    Other learners' loaders call it with their own folder and checkpoint name."""
    if source.startswith(PRETRAINED_PREFIX):
        path = pretrained_path(source, pretrained_dir)
        return path if path.is_file() else None
    path = Path(source)
    if path.is_dir():
        latest = path / "checkpoints" / checkpoint
        return latest if latest.is_file() else None
    return path if path.suffix == ".pt" and path.is_file() else None


@hookimpl
def skillforge_load_policy(source: str, device: str) -> Any:
    """A policy file of ours, or None for anything else."""
    path = candidate_file(source)
    if path is None:
        return None
    from skillforge.plugins.learners.policies.checkpoint import is_policy_file, load_file
    from skillforge.plugins.learners.policies.policy import load_policy

    payload = load_file(path, "cpu")
    if not is_policy_file(payload):
        return None
    return load_policy(path, device, payload=payload, source=source)
