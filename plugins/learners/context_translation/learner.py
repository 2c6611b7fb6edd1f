"""The ``context_translation`` learner: demonstrations in, a translator and its held-out Table 2 out.

One run: open (or film) a demonstration dataset, fit the translator on the train split's pairs, keep the
checkpoint that scores best on the validation demonstrations' contexts, then judge it on ``eval_contexts`` fresh
target contexts that no choice looked at and print that table. Losses and sample translations go to the run's
Rerun trace and ``metrics.jsonl``; ``checkpoints/translator.pt`` is written atomically whenever validation improves.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path
from typing import Any

from skillforge.capabilities import Demonstrates
from skillforge.errors import ConfigError, DatasetError, Interrupted
from skillforge.interrupts import StopRequests
from skillforge.learner import LearnerContext
from skillforge.plugins.learners.context_translation.learner_config import (
    LearnerConfig,
    check_learner,
    translation_config,
)

CHECKPOINT = "translator.pt"
STATE_FILE = "training_state.pt"  # resume.py: what an exact resume needs
MAX_VALIDATION_SOURCES = 20  # validation translates this many training videos into each validation context


class ContextTranslationLearner:
    def __init__(self, config: LearnerConfig) -> None:
        check_learner(config)
        self.config = config
        self.resume_state = None  # learner.resume's training state, read and checked by prepare

    def prepare(self, plugins, env) -> None:
        grid = getattr(getattr(env.unwrapped, "config", None), "grid", None)
        if getattr(grid, "open_beyond", False) and self.config.judge.cell == "detected":
            raise ConfigError("task.grid.open_beyond leaves several cells empty, and the paper's judge cannot tell "
                              "from the first frame which one is the target; set learner.judge.cell=known")
        if self.config.resume:
            self.resume_state = self._read_resume()
            return
        if not self.config.demos and not isinstance(env.unwrapped, Demonstrates):
            raise ConfigError(f"learner=context_translation films demonstrations when learner.demos is empty, and "
                              f"task '{getattr(env.unwrapped, 'task_name', type(env.unwrapped).__name__)}' has no "
                              "demonstrator; pass learner.demos=DATASET or choose a task that demonstrates")
        if self.config.demos:
            from skillforge.demos.dataset import open_dataset

            dataset = open_dataset(self.config.demos)  # a damaged dataset is refused before the run directory exists
            task = getattr(env.unwrapped, "task_name", None)
            if dataset.header.get("task") != task:
                raise DatasetError(f"{dataset.root} holds demonstrations of task '{dataset.header.get('task')}', "
                                   f"not '{task}'; pass task={dataset.header.get('task')} or another learner.demos")

    def run(self, ctx: LearnerContext) -> dict[str, Any]:
        import torch

        from skillforge.demos.dataset import open_dataset
        from skillforge.plugins.learners.context_translation.assess import (
            assess,
            sources_from_videos,
            targets_of,
            validation_score,
        )
        from skillforge.plugins.learners.context_translation.checkpoint import save_translator
        from skillforge.plugins.learners.context_translation.sequences import SEQUENCES_KEY, pick_sequences, to_payload
        from skillforge.plugins.learners.context_translation.training import train
        from skillforge.tracing.events import TrainingLog

        cfg = self.config
        torch.set_num_threads(cfg.torch_threads)
        task = ctx.config.selection["task"]
        resumed = self.resume_state
        if resumed is not None:  # its own demonstrations, as it split them
            dataset = open_dataset(resumed.extra["dataset"], verify=False)
        elif cfg.demos:
            dataset = open_dataset(cfg.demos, verify=False)  # prepare() checked every file's checksum
        else:
            dataset = open_dataset(self._film(ctx, task, "demos", cfg.views))
        views = list(resumed.extra["views"]) if resumed is not None else list(cfg.views or dataset.views)
        train_ids = list(dataset.ids_of("train"))[: cfg.train_demos or None]
        if resumed is not None:
            train_ids = list(resumed.extra["train_ids"])
        validation_ids = list(dataset.ids_of("validation"))
        if len(train_ids) < 2 or not validation_ids:
            raise DatasetError(f"{dataset.root} has {len(train_ids)} train and {len(validation_ids)} validation "
                               "demonstrations; the learner needs at least 2 and 1")
        videos, demo_index, view_of = dataset.videos(train_ids, views)
        sources = sources_from_videos(videos, demo_index, view_of, train_ids)
        step = max(1, len(sources.final) // MAX_VALIDATION_SOURCES)
        validation_sources = dataclasses.replace(sources, first=sources.first[::step], final=sources.final[::step],
                                                 views=sources.views[::step], ids=sources.ids[::step])
        validation_targets = [targets_of(dataset, validation_ids, v, cfg.judge.cell) for v in views]
        config = translation_config(cfg)
        run = ctx.run

        last_step = [0]

        def on_log(step: int, parts: dict[str, float], sample: dict) -> None:
            last_step[0] = step
            run.log_metrics({"step": step, **parts})
            run.hooks.training_log(run, TrainingLog(step=step, scalars=parts, images=sample))

        def validate(model) -> dict[str, float]:  # called right after the same step's on_log
            scores = validation_score(model, validation_sources, validation_targets, cfg.judge)
            run.log_metrics({"step": last_step[0], "validation": scores})
            run.hooks.training_log(run, TrainingLog(step=last_step[0], scalars={
                f"validation/{'success' if k == 'score' else k}": v for k, v in scores.items()}))
            return scores

        path = run.checkpoint_dir / CHECKPOINT
        payload = {"learner": dataclasses.asdict(cfg), "run_config": run.config, "dataset": str(dataset.root),
                   "sources": {"first": torch.from_numpy(sources.first), "final": torch.from_numpy(sources.final),
                               "views": list(sources.views), "ids": list(sources.ids)}}
        if cfg.reward_demos:
            payload[SEQUENCES_KEY] = to_payload(pick_sequences(dataset, train_ids, views, cfg.reward_demos))
        # the best validated weights are on disk from the first validation on: an interrupted run keeps them
        with StopRequests("this training step") as stops:
            result = train(videos, demo_index, config, seed=ctx.seed, progress=cfg.progress, checkpoint_path=path,
                           on_log=on_log, validate=validate, validate_every=cfg.validate_every,
                           checkpoint_extra=payload, stops=stops, state_path=run.checkpoint_dir / STATE_FILE,
                           resume=resumed, state_extra={"dataset": str(dataset.root), "views": views,
                                                        "train_ids": train_ids})
        payload.update(best_step=result.best_step, validation=result.validation)
        save_translator(path, result.model, config, step=result.best_step, history=result.history, extra=payload)
        summary: dict[str, Any] = {"checkpoint": str(path), "dataset": str(dataset.root), "best_step": result.best_step,
                                   "train_seconds": round(result.seconds, 1), "train_demos": len(train_ids),
                                   "validation_success_rate": max((v["score"] for v in result.validation),
                                                                  default=None)}
        if result.stopped_at is not None:  # the best weights so far are on disk; judging them is left to the user
            summary.update(stop_reason="interrupted", steps=result.stopped_at)
            raise Interrupted(f"stopped after training step {result.stopped_at} of {config.train.steps}; the best "
                              f"translator so far (step {result.best_step}) is {path} (judge it: skillforge eval {path}); "
                              f"continue with: skillforge run config={run.run_dir}/config.yaml resume={run.run_dir}",
                              summary)
        if cfg.eval_contexts:
            held_out = open_dataset(self._film(ctx, task, "eval", views))
            targets = [targets_of(held_out, list(held_out.ids), v, cfg.judge.cell) for v in views]
            table = assess(result.model, sources, targets, cfg.judge, run.run_dir / "eval",
                           title=f"context translation, {len(train_ids)} demos, held-out contexts "
                                 f"(seed {cfg.eval_seed})",
                           extra={"eval_seed": cfg.eval_seed, "eval_contexts_dir": str(held_out.root)})
            payload["held_out"] = {"success_rate": table["success_rate"], "ci95": table["ci95"],
                                   "per_view": {v: r["success_rate"] for v, r in table["per_view"].items()},
                                   "contexts": table["contexts"], "seed": cfg.eval_seed}
            save_translator(path, result.model, config, step=result.best_step, history=result.history, extra=payload)
            summary.update(success_rate=table["success_rate"], ci95=table["ci95"],
                           per_view={v: r["success_rate"] for v, r in table["per_view"].items()},
                           baselines={m: r["success_rate"] for m, r in table["baselines"].items()})
            print((run.run_dir / "eval" / "eval.md").read_text(), file=sys.stderr)
        return summary

    def _read_resume(self):
        """learner.resume's state, refused in one line when this run's translator would train otherwise."""
        from skillforge.demos.dataset import open_dataset
        from skillforge.plugins.learners.context_translation.config import config_to_dict
        from skillforge.plugins.learners.context_translation.resume import changed_keys, load_state

        state = load_state(self.config.resume)
        changed = changed_keys(state.config, config_to_dict(translation_config(self.config)))
        if changed:
            raise ConfigError(f"resume={self.config.resume} trained with other {', '.join(changed)}; resume it with "
                              "its own config (config=<run>/config.yaml), only train.steps may grow")
        if state.step >= self.config.train.steps:
            raise ConfigError(f"resume={self.config.resume} has trained all {state.step} steps; raise "
                              f"learner.train.steps above {state.step} to go on")
        open_dataset(state.extra["dataset"])  # its demonstrations must still be there, undamaged
        return state

    def _film(self, ctx: LearnerContext, task: str, purpose: str, views: list[str]) -> Path:
        """A new dataset under the run directory: training demonstrations, or held-out evaluation contexts seen
        from the views the translator was trained on (empty: the task's own)."""
        from skillforge.demos.generate import DemosConfig, generate

        cfg = self.config
        views = tuple(views)
        if purpose == "demos":
            options = DemosConfig(n=cfg.demos_n, validation=cfg.demos_validation, seed=cfg.demos_seed, views=views,
                                  workers=cfg.workers, progress=cfg.progress)
        else:
            options = DemosConfig(n=cfg.eval_contexts, validation=0, seed=cfg.eval_seed, purpose="eval",
                                  views=views, workers=cfg.workers, progress=cfg.progress, viewing_size=0)
        return generate(ctx.env_factory, task, options, ctx.run.run_dir / ("demos" if purpose == "demos" else "eval"))
