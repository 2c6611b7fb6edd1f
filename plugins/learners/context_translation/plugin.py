"""Registers the ``context_translation`` learner and loads its translator files for ``skillforge eval``.

Torch-free at import: the factory and the loader import the model only when they are used.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from skillforge.hooks import hookimpl

PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"


def make_context_translation(config: Any) -> Any:
    from skillforge.plugins.learners.context_translation.learner import ContextTranslationLearner

    return ContextTranslationLearner(config)


@hookimpl
def skillforge_register_learners(registrar) -> None:
    from skillforge.plugins.learners.context_translation.learner_config import LearnerConfig

    registrar.add("context_translation", make_context_translation, LearnerConfig,
                  "context translation (seed paper §3.2, Liu et al. 2018): demonstration videos translated into a "
                  "new context from its first frame; trains on a demos dataset, ends with a held-out Table 2",
                  shorthands={"resume": "resume"})


def translator_file(source: str) -> Path | None:
    """The translator file ``source`` names if it could be ours: a shipped name, a run's translator, a .pt."""
    from skillforge.plugins.learners.context_translation.learner import CHECKPOINT
    from skillforge.plugins.learners.policies.loader import candidate_file

    return candidate_file(source, PRETRAINED_DIR, CHECKPOINT)


@hookimpl
def skillforge_load_policy(source: str, device: str) -> Any:
    """A translator that ``skillforge eval`` runs through its own evaluation; None for anything else."""
    path = translator_file(source)
    if path is None:
        return None
    from skillforge.plugins.learners.context_translation.artifact import load_artifact

    return load_artifact(path, source, device)
