"""The marker plugins decorate their hook implementations with, and the typed calls the core makes.

The core never calls a hook by its string name: :class:`Hooks` has one method per hook of
``hookspecs`` (tests/test_hook_docs.py fails when one is missing), so a typo is an AttributeError at
the call site and an editor can follow every call.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import pluggy

from skillforge.errors import PluginError, SkillforgeError

if TYPE_CHECKING:
    from skillforge.runs import RunContext
    from skillforge.tracing.events import EpisodeEnd, EpisodeStart, SkillEnd, SkillStart, StepRecord, TrainingLog

hookimpl = pluggy.HookimplMarker("skillforge")


class Hooks:
    """Every run-time hook as a method; without a plugin manager each call does nothing."""

    def __init__(self, manager: pluggy.PluginManager | None = None) -> None:
        self._relay = manager.hook if manager is not None else None

    @property
    def active(self) -> bool:
        return self._relay is not None

    def _call(self, hook: str, **kwargs: Any) -> Any:
        """Call ``hook`` on every plugin; an exception from one comes out as a one-line PluginError naming the
        plugin and the hook (the original chained), not as a traceback from deep inside pluggy."""
        caller = getattr(self._relay, hook)
        try:
            return caller(**kwargs)
        except (KeyboardInterrupt, SkillforgeError):  # a plugin's own one-line error says it best
            raise
        except Exception as exc:
            culprit = _raising_plugin(caller, exc)
            if culprit is None:
                raise
            first = str(exc).strip().splitlines()
            raise PluginError(f"plugin '{culprit}' raised in hook {hook}: {type(exc).__name__}: "
                              f"{first[0] if first else ''}".rstrip(": ")) from exc

    def run_start(self, run: RunContext) -> None:
        if self._relay is not None:
            self._call("skillforge_run_start", run=run)

    def run_end(self, run: RunContext, summary: dict[str, Any]) -> None:
        if self._relay is not None:
            self._call("skillforge_run_end", run=run, summary=summary)

    def episode_start(self, run: RunContext, event: EpisodeStart) -> None:
        if self._relay is not None:
            self._call("skillforge_episode_start", run=run, event=event)

    def step(self, run: RunContext, record: StepRecord) -> None:
        if self._relay is not None:
            self._call("skillforge_step", run=run, record=record)

    def episode_end(self, run: RunContext, event: EpisodeEnd) -> None:
        if self._relay is not None:
            self._call("skillforge_episode_end", run=run, event=event)

    def skill_start(self, run: RunContext, event: SkillStart) -> None:
        if self._relay is not None:
            self._call("skillforge_skill_start", run=run, event=event)

    def skill_end(self, run: RunContext, event: SkillEnd) -> None:
        if self._relay is not None:
            self._call("skillforge_skill_end", run=run, event=event)

    def training_log(self, run: RunContext, event: TrainingLog) -> None:
        if self._relay is not None:
            self._call("skillforge_training_log", run=run, event=event)

    def load_policy(self, source: str, device: str) -> Any:
        if self._relay is None:
            return None
        return self._call("skillforge_load_policy", source=source, device=device)


def _raising_plugin(caller: pluggy.HookCaller, exc: BaseException) -> str | None:
    """The name of the plugin whose implementation of ``caller`` is in ``exc``'s traceback, if one is."""
    codes = {}
    for impl in caller.get_hookimpls():
        code = getattr(impl.function, "__code__", None)
        if code is not None:
            codes[code] = impl.plugin_name
    tb = exc.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code in codes:
            return codes[tb.tb_frame.f_code]
        tb = tb.tb_next
    return None


NO_HOOKS = Hooks()
