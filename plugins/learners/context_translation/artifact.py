"""A translator file as ``skillforge eval`` sees it: not a policy, but a thing that evaluates itself.

``evaluate`` films ``contexts`` fresh held-out target contexts with the task's demonstrator (seed ``seed``,
purpose eval: never a training context), translates the training demonstrations the file carries into each, and
writes the same table, pictures and JSON a training run ends with.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from skillforge.errors import ConfigError
from skillforge.plugins.learners.context_translation.checkpoint import (
    FORMAT,
    TranslatorFileError,
    load_translator,
    read_translator_file,
)
from skillforge.plugins.learners.context_translation.evaluation import Sources
from skillforge.plugins.learners.context_translation.learner_config import JudgeConfig


class TranslatorArtifact:
    """A loaded translator, the frames it was trained on, and the run config it came from (``config``)."""

    def __init__(self, path: Path, source: str, payload: dict[str, Any], device: str) -> None:
        if "sources" not in payload:
            raise TranslatorFileError(f"{path} carries no training frames to translate (written by train() alone, "
                                      "not by a learner=context_translation run); evaluate it from Python with "
                                      "assess()")
        self.path, self.source = path, source
        self.model, self.translation_config = load_translator(path, device)
        self.config = payload.get("run_config")
        frames = payload["sources"]
        self.sources = Sources(first=frames["first"].numpy(), final=frames["final"].numpy(),
                               views=list(frames["views"]), ids=list(frames["ids"]))
        judge = (payload.get("learner") or {}).get("judge") or {}
        self.judge = JudgeConfig(**judge)
        self.best_step = payload.get("best_step", payload.get("step"))
        learner = payload.get("learner") or {}
        validation = payload.get("validation") or [{}]
        self.card = {"source": source, "file": str(path), "learner": "context_translation",
                     "preset": self.translation_config.preset, "demos": len(set(self.sources.ids)),
                     "views": self.views, "dataset": payload.get("dataset"), "best_step": self.best_step,
                     "validation_success_rate": max(v.get("score", float("nan")) for v in validation),
                     "judge": {"threshold_px": self.judge.threshold_px, "cell": self.judge.cell},
                     "held_out": payload.get("held_out") or "not evaluated in the file; run skillforge eval",
                     "demos_source": learner.get("demos") or "filmed by the run"}

    @property
    def views(self) -> list[str]:
        return list(dict.fromkeys(self.sources.views))

    def evaluate(self, factory, cfg, *, progress: bool = True) -> tuple[dict[str, Any], Path]:
        from skillforge.demos.dataset import open_dataset
        from skillforge.demos.generate import DemosConfig, generate
        from skillforge.plugins.learners.context_translation.assess import assess, targets_of
        from skillforge.runs import create_run_dir

        if cfg.contexts < 2:
            raise ConfigError(f"contexts={cfg.contexts}: a translator is judged on at least 2 held-out contexts")
        task = factory.config["select"]["task"]
        out = create_run_dir(Path(cfg.root), f"eval-{task}", self.source.replace("/", "_").replace(":", "-")[-40:])
        options = DemosConfig(n=cfg.contexts, validation=0, seed=cfg.seed, purpose="eval",
                              views=tuple(self.views), workers=cfg.workers, progress=progress, viewing_size=0)
        held_out = open_dataset(generate(factory, task, options, out))
        targets = [targets_of(held_out, list(held_out.ids), v, self.judge.cell) for v in self.views]
        result = assess(self.model, self.sources, targets, self.judge, out,
                        title=f"{self.source}: {len(set(self.sources.ids))} demos into held-out contexts "
                              f"(seed {cfg.seed})",
                        extra={"source": self.source, "task": task, "seed": cfg.seed, "eval_dir": str(out)})
        return result, out


def load_artifact(path: Path, source: str, device: str) -> TranslatorArtifact | None:
    """The artifact, or None when ``path`` is a .pt of another kind (a policy file)."""
    import torch

    try:
        peek = torch.load(path, map_location="cpu", weights_only=True)
    except Exception:  # noqa: BLE001 - any unreadable file is not ours to judge
        return None  # not loadable as ours: the policies plugin (or none) gives the error
    if not isinstance(peek, dict) or peek.get("format") != FORMAT:
        return None
    return TranslatorArtifact(path, source, read_translator_file(path), device)


