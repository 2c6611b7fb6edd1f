"""Composing a run's config from component dataclasses and ``key=value`` overrides (OmegaConf).

Each selected component contributes its typed config dataclass as a section (``task.*``,
``learner.*``, ``robot.*``, ``reward.*``); ``run.*``, ``trace.*`` and ``seed`` belong to the core.
OmegaConf does the typing and merging; this module turns its errors into one-line messages that
name the key, the expected type and the closest valid keys.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import ConfigKeyError, OmegaConfBaseException, ValidationError

from skillforge.errors import ConfigError
from skillforge.fields import check_ranges, training_aids, valid
from skillforge.registry import ComponentSpec, Registry
from skillforge.runs import TraceConfig

SELECTORS = ("task", "learner", "robot", "reward")
CORE_SHORTHANDS = {  # short top-level forms of the core's frequent keys; components add their own
    "trace": "trace.enabled",  # trace=false
    "episodes": "run.episodes",
}


@dataclass(kw_only=True)
class RunSection:
    """Where a run writes and how long it lasts (for learners that count episodes)."""

    root: str = field(default="runs", metadata={"help": "folder that holds run directories"})
    episodes: int = field(default=3, metadata=valid("episodes to run (learners without their own budget)", at_least=1))


@dataclass(kw_only=True)
class EmptyConfig:
    """Config of a component that takes no parameters."""


@dataclass(kw_only=True)
class ResolvedConfig:
    """A fully resolved run config: the chosen components and each section as its dataclass."""

    selection: dict[str, str | None]
    specs: dict[str, ComponentSpec | None]
    sections: dict[str, Any]  # "task", "learner", "robot", "reward", "run", "trace" -> dataclass
    seed: int

    def __getattr__(self, name: str) -> Any:
        sections = self.__dict__.get("sections", {})
        if name in sections:
            return sections[name]
        raise AttributeError(name)

    def to_dict(self) -> dict[str, Any]:
        data: dict[str, Any] = {"select": dict(self.selection), "seed": self.seed}
        for name, section in self.sections.items():
            data[name] = dataclasses.asdict(section) if section is not None else {}
        return _plain(data)

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)


def _plain(value: Any) -> Any:
    """Tuples to lists, so the YAML is plain and reloads through OmegaConf."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def parse_overrides(args: list[str]) -> dict[str, str]:
    """``["task=reach", "seed=3"]`` -> ordered dict; later keys win."""
    parsed: dict[str, str] = {}
    for arg in args:
        key, sep, value = arg.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"override '{arg}' must look like key=value (e.g. task=reach, seed=3)")
        parsed[key.strip()] = value.strip()
    return parsed


def load_config_file(path: str) -> dict[str, Any]:
    """A run's ``config.yaml``, as written by ``skillforge run``."""
    file = Path(path)
    if file.is_dir():
        file = file / "config.yaml"
    if not file.is_file():
        raise ConfigError(f"config file {file} not found; pass config=<run dir>/config.yaml")
    try:
        data = yaml.safe_load(file.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(f"config file {file} is not UTF-8 text (byte {exc.start}); save it as UTF-8") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {file} is not valid YAML: {str(exc).splitlines()[0]}") from exc
    if not isinstance(data, dict) or not isinstance(data.get("select"), dict):
        raise ConfigError(f"config file {file} has no 'select' section; it must be a skillforge run config.yaml")
    return data


def _select(registry: Registry, chosen: dict[str, Any], need_learner: bool = True,
            ) -> tuple[dict[str, str | None], dict[str, ComponentSpec | None]]:
    for kind in ("task", "learner") if need_learner else ("task",):
        if not chosen.get(kind):
            raise ConfigError(f"no {kind} given; add {kind}=NAME (available: {', '.join(registry.names(kind)) or 'none'})")
    task = registry.get("task", chosen["task"])
    selection: dict[str, str | None] = {
        "task": task.name,
        "learner": registry.get("learner", chosen["learner"]).name if chosen.get("learner") else None,
        "robot": chosen.get("robot") or task.defaults.get("robot"),
        "reward": chosen.get("reward") or task.defaults.get("reward"),
    }
    if not selection["robot"]:
        raise ConfigError(f"task '{task.name}' names no default robot; add robot=NAME "
                          f"(available: {', '.join(registry.names('robot'))})")
    specs = {kind: registry.get(kind, name) if name else None for kind, name in selection.items()}
    return selection, specs


def task_presets(spec: ComponentSpec) -> dict[str, Path]:
    """The config files a task ships for its learners (``registrar.add(..., presets=FOLDER)``): name -> file."""
    folder = spec.defaults.get("presets")
    return {p.stem: p for p in sorted(Path(folder).glob("*.yaml"))} if folder else {}


def load_preset(registry: Registry, chosen: dict[str, Any], name: str) -> dict[str, Any]:
    """``preset=NAME``: the selected task's ``presets/NAME.yaml``, a partial config laid over the defaults (and
    over ``config=``), under the command line. Its ``select`` picks components not chosen otherwise and must
    agree with those that are. Presets belong to the task they were tuned for (a paper's Table 2 for grasp)."""
    if not chosen.get("task"):
        raise ConfigError(f"preset={name} is a task's preset; add task=NAME first")
    task = registry.get("task", chosen["task"])
    presets = task_presets(task)
    if name not in presets:
        known = ", ".join(presets) or "none"
        raise ConfigError(f"task '{task.name}' has no preset '{name}'; its presets: {known}")
    data = yaml.safe_load(presets[name].read_text()) or {}
    for kind, component in (data.get("select") or {}).items():
        if chosen.get(kind) and chosen[kind] != component:
            raise ConfigError(f"preset={name} of task '{task.name}' is for {kind}={component}, not {chosen[kind]}")
        chosen[kind] = component
    return data


def declared_defaults(registry: Registry, chosen: dict[str, Any]) -> dict[str, Any]:
    """What the chosen task declares for the chosen learner (``registrar.add(..., learner_defaults=FOLDER)``:
    ``FOLDER/<learner>.yaml``): a partial config laid over the components' own defaults, under the command line. Its
    ``select`` picks components not chosen otherwise (the reward the task trains that learner with). A config file
    (``config=``, a stored run's) is read as it is written, without it: an older run's file may lack keys that this
    would fill. ``preset=NAME`` replaces it and ``preset=none`` leaves it out, so a paper's preset stays the paper's."""
    if not chosen.get("task") or not chosen.get("learner"):
        return {}
    task, learner = registry.get("task", chosen["task"]), registry.get("learner", chosen["learner"])
    folder = task.defaults.get("learner_defaults")
    file = Path(folder) / f"{learner.name}.yaml" if folder else None
    if file is None or not file.is_file():
        return {}
    data = yaml.safe_load(file.read_text()) or {}
    for kind, component in (data.get("select") or {}).items():
        if not chosen.get(kind):
            chosen[kind] = component
    return data


def upgrade_section(spec: ComponentSpec, section: dict[str, Any]) -> dict[str, Any]:
    """A stored section in the component's current layout: ``registrar.add(..., upgrade=fn)`` maps what an older
    version wrote (flat keys that are now nested, renamed keys) onto today's keys; without one it is unchanged."""
    upgrade = spec.defaults.get("upgrade")
    return upgrade(dict(section)) if upgrade is not None else section


def config_differences(old: dict[str, Any], new: dict[str, Any], ignore: tuple[str, ...] = ("resume",),
                       prefix: str = "") -> dict[str, tuple[Any, Any]]:
    """Dotted keys whose value differs between two nested config dicts, as (old, new); keys in ``ignore`` (dotted)
    are left out: what a resume compares its checkpoint's config with."""
    found: dict[str, tuple[Any, Any]] = {}
    for key in sorted(set(old) | set(new)):
        a, b, name = old.get(key), new.get(key), f"{prefix}{key}"
        if isinstance(a, dict) and isinstance(b, dict):
            found.update(config_differences(a, b, ignore, f"{name}."))
        elif a != b and name not in ignore:
            found[name] = (a, b)
    return found


def without_learner(config: dict[str, Any], registry: Registry | None = None) -> dict[str, Any]:
    """A resolved config dict with its learner dropped: what evaluation composes a trained policy's task from.
    With ``registry``, the task's training aids (fields declared ``training_only``, such as a fixed pool of
    contexts) are put back to their defaults too, so that the policy is judged on the task itself."""
    out = {**{k: v for k, v in config.items() if k != "learner"},
           "select": {k: v for k, v in (config.get("select") or {}).items() if k != "learner"}}
    task = out["select"].get("task")
    if registry is None or not isinstance(task, str) or not isinstance(out.get("task"), dict) \
            or task not in registry.names("task"):
        return out
    section = copy.deepcopy(out["task"])
    for key, default in training_aids(registry.get("task", task).config_cls).items():
        node, leaf = holder(section, key)
        if node is not None:
            node[leaf] = default
    out["task"] = section
    return out


def holder(section: dict[str, Any], dotted: str) -> tuple[dict[str, Any] | None, str]:
    """The dict in ``section`` that holds ``dotted``'s last part, and that part (None where the path has no such
    key): ``holder(task, "actions.grasp_height")`` -> ``(task["actions"], "grasp_height")``."""
    *parents, leaf = dotted.split(".")
    node: Any = section
    for parent in parents:
        node = node.get(parent) if isinstance(node, dict) else None
    return (node, leaf) if isinstance(node, dict) and leaf in node else (None, leaf)


def dotted_leaves(section: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """A nested config section's leaves by dotted key: ``{"actions": {"frame": "tool"}}`` -> ``{"actions.frame":
    "tool"}``."""
    leaves: dict[str, Any] = {}
    for key, value in section.items():
        if isinstance(value, dict):
            leaves.update(dotted_leaves(value, f"{prefix}{key}."))
        else:
            leaves[f"{prefix}{key}"] = value
    return leaves


def shorthands(specs: dict[str, ComponentSpec | None]) -> dict[str, str]:
    """Top-level keys and the dotted keys they stand for: the core's, plus each selected component's.

    A component declares them when it registers, ``registrar.add(..., shorthands={"skills": "skills"})``:
    ``skills=EXPR`` then means ``learner.skills=EXPR`` while that learner is selected.
    """
    table = dict(CORE_SHORTHANDS)
    for kind, spec in specs.items():
        for short, key in (spec.defaults.get("shorthands", {}) if spec else {}).items():
            table[short] = f"{kind}.{key}"
    return table


def _section_classes(specs: dict[str, ComponentSpec | None]) -> dict[str, type]:
    classes = {kind: (spec.config_cls if spec else EmptyConfig) for kind, spec in specs.items()}
    classes.update(run=RunSection, trace=TraceConfig)
    return classes


def field_docs(classes: dict[str, type]) -> dict[str, tuple[str, Any, str]]:
    """Every dotted key -> (type name, default, help), recursing into nested dataclasses."""
    docs: dict[str, tuple[str, Any, str]] = {"seed": ("int", 0, "seed of every random generator in the run")}

    def visit(prefix: str, cls: type) -> None:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            hint = hints.get(f.name, f.type)
            if dataclasses.is_dataclass(hint):
                visit(f"{prefix}{f.name}.", hint)  # type: ignore[arg-type]
                continue
            default = f.default if f.default is not dataclasses.MISSING else (
                f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
            docs[f"{prefix}{f.name}"] = (_type_name(hint), default, f.metadata.get("help", ""))

    for section, cls in classes.items():
        visit(f"{section}.", cls)
    return docs


def group_shorthands(classes: dict[str, type]) -> dict[str, str]:
    """Dotted config groups that take a bare value, and the field it sets: a group's dataclass declares it as
    ``SHORTHAND: ClassVar[str] = "set"``, so ``task.objects=tools`` means ``task.objects.set=tools``."""
    found: dict[str, str] = {}

    def visit(prefix: str, cls: type) -> None:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            hint = hints.get(f.name, f.type)
            if dataclasses.is_dataclass(hint):
                shorthand = getattr(hint, "SHORTHAND", None)
                if shorthand:
                    found[f"{prefix}{f.name}"] = f"{prefix}{f.name}.{shorthand}"
                visit(f"{prefix}{f.name}.", hint)  # type: ignore[arg-type]

    for section, cls in classes.items():
        visit(f"{section}.", cls)
    return found


def _type_name(hint: Any) -> str:
    if isinstance(hint, type):
        return hint.__name__
    return str(hint).replace("typing.", "")


def _merge_override(cfg: DictConfig, key: str, value: str, docs: dict[str, tuple[str, Any, str]]) -> DictConfig:
    shown = value if value.isprintable() and value.strip() == value and value else repr(value)
    try:
        return OmegaConf.merge(cfg, OmegaConf.from_dotlist([f"{key}={value}"]))  # type: ignore[return-value]
    except ConfigKeyError as exc:
        raise ConfigError(_unknown_key_message(key, docs)) from exc
    except ValidationError as exc:
        expected = docs.get(key, ("a value of the right type",))[0]
        if not value.strip():
            raise ConfigError(f"override {key}= has no value; give it one ({expected}, e.g. "
                              f"{key}={docs.get(key, ('', ''))[1]!r})") from exc
        raise ConfigError(f"override {key}={shown}: expected {expected}, got {value!r}") from exc
    except (OmegaConfBaseException, yaml.YAMLError, ValueError, TypeError, OverflowError) as exc:
        first = str(exc).strip().splitlines()
        raise ConfigError(f"override {key}={shown} is not a value skillforge can read "
                          f"({first[0] if first else type(exc).__name__}); quote it or fix its brackets") from exc


def _unknown_key_message(key: str, docs: dict[str, tuple[str, Any, str]]) -> str:
    section = key.split(".")[0]
    candidates = list(docs)
    close = difflib.get_close_matches(key, candidates, n=3, cutoff=0.5)
    if not close:
        close = [k for k in candidates if k.startswith(section + ".")][:5]
    hint = f"; closest valid keys: {', '.join(close)}" if close else ""
    return f"unknown config key '{key}'{hint} (skillforge show ... lists them all)"


def compose(registry: Registry, overrides: list[str], base_config: dict[str, Any] | None = None,
            need_learner: bool = True) -> ResolvedConfig:
    """Select components, build their typed sections and apply file and command-line overrides.

    ``base_config`` is a resolved config as a dict (``ResolvedConfig.to_dict()``), used like ``config=FILE``;
    ``need_learner=False`` lets a config without a learner resolve (evaluation needs none).
    """
    cli = parse_overrides(overrides)
    file_layer: dict[str, Any] = load_config_file(cli.pop("config")) if "config" in cli else dict(base_config or {})
    chosen = dict(file_layer.get("select", {}))
    chosen.update({k: cli.pop(k) for k in SELECTORS if k in cli})
    for kind, name in chosen.items():
        if name is not None and not isinstance(name, str):
            raise ConfigError(f"select.{kind}={name!r} is no component name; give a name (skillforge list {kind}s)")
    preset_name = cli.pop("preset", None)
    preset = load_preset(registry, chosen, preset_name) if preset_name not in (None, "none") else {}
    declared = declared_defaults(registry, chosen) if preset_name is None and not file_layer else {}
    selection, specs = _select(registry, chosen, need_learner)
    for short, full in shorthands(specs).items():
        if short in cli:
            cli[full] = cli.pop(short)
    classes = _section_classes(specs)
    docs = field_docs(classes)
    for group, key in group_shorthands(classes).items():
        if group in cli:
            cli[key] = cli.pop(group)

    base = OmegaConf.create({"seed": 0})
    for name, cls in classes.items():
        base[name] = OmegaConf.structured(cls)
    OmegaConf.set_struct(base, True)
    if declared:
        try:
            base = OmegaConf.merge(base, OmegaConf.create({k: v for k, v in declared.items() if k != "select"}))  # type: ignore[assignment]
        except OmegaConfBaseException as exc:
            raise ConfigError(f"task '{selection['task']}' declares {selection['learner']} defaults that do not fit: "
                              f"{str(exc).splitlines()[0]}") from exc
    if file_layer:
        stored = {k: v for k, v in file_layer.items() if k in classes or k == "seed"}
        for kind in SELECTORS:  # a section whose component is re-selected starts from defaults
            if chosen.get(kind) != file_layer["select"].get(kind):
                stored.pop(kind, None)
            elif kind in stored and specs.get(kind) is not None and isinstance(stored[kind], dict):
                stored[kind] = upgrade_section(specs[kind], stored[kind])  # type: ignore[arg-type]
        try:
            base = OmegaConf.merge(base, OmegaConf.create(stored))  # type: ignore[assignment]
        except OmegaConfBaseException as exc:
            raise ConfigError(f"config file does not fit the selected components: {str(exc).splitlines()[0]}") from exc
    if preset:
        try:
            base = OmegaConf.merge(base, OmegaConf.create({k: v for k, v in preset.items() if k != "select"}))  # type: ignore[assignment]
        except OmegaConfBaseException as exc:
            raise ConfigError(f"preset does not fit the selected components: {str(exc).splitlines()[0]}") from exc
    for key, value in cli.items():
        base = _merge_override(base, key, value, docs)
    try:
        sections = {name: OmegaConf.to_object(base[name]) for name in classes}
        seed = parse_seed(base.seed)
    except OmegaConfBaseException as exc:  # ${...} interpolations that point nowhere, say
        first = str(exc).strip().splitlines()
        raise ConfigError(f"the config does not resolve: {first[0] if first else type(exc).__name__} (a value "
                          "written ${...} is an OmegaConf interpolation; quote it to mean the text)") from exc
    problems = [p for name, section in sections.items() for p in check_ranges(section, name)]
    if problems:
        raise ConfigError("; ".join(problems))
    return ResolvedConfig(selection=selection, specs=specs, sections=sections, seed=seed)


def parse_seed(value: Any, key: str = "seed") -> int:
    """A seed is a whole number >= 0 (numpy's and gymnasium's seeding refuse negative ones; 1.5 is no seed)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = float("nan")
    if not (math.isfinite(number) and number == int(number) and number >= 0) or isinstance(value, bool):
        raise ConfigError(f"{key}={value} must be a whole number >= 0")
    return int(number)


def describe(resolved: ResolvedConfig) -> str:
    """The resolved config as YAML-like text with each field's type and help, for ``skillforge show``."""
    docs = field_docs(_section_classes(resolved.specs))
    data = resolved.to_dict()
    lines = ["select:  # components; change with task=, learner=, robot=, reward="]
    lines += [f"  {k}: {v}" for k, v in data["select"].items()]
    lines.append(f"seed: {data['seed']}  # int: {docs['seed'][2]}")

    def emit(prefix: str, values: dict[str, Any], indent: int) -> None:
        for key, value in values.items():
            dotted = f"{prefix}.{key}"
            if isinstance(value, dict) and value:
                lines.append(f"{'  ' * indent}{key}:")
                emit(dotted, value, indent + 1)
                continue
            type_name, default, help_text = docs.get(dotted, ("", None, ""))
            note = f"  # {type_name}: {help_text}" if help_text else (f"  # {type_name}" if type_name else "")
            if default is not None and _plain(default) != value:
                note += f" (default {_plain(default)})"
            lines.append(f"{'  ' * indent}{key}: {yaml.safe_dump(value, default_flow_style=True).strip().removesuffix('...').strip()}{note}")

    for section in resolved.sections:
        spec = resolved.specs.get(section)
        title = f"  # {spec.kind} '{spec.name}': {spec.description}" if spec else ""
        lines.append(f"{section}:{title}")
        emit(section, data[section], 1)
    return "\n".join(lines)
