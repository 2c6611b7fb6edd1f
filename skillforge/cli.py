"""The ``skillforge`` command: run, eval, show, list, plugins, new, view, inspect."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from skillforge.errors import Interrupted, SkillforgeError
from skillforge.registry import KINDS

KIND_PLURALS = {f"{kind}s": kind for kind in KINDS}


def _plugins():
    """The installed plugins, loaded once per command and passed to whatever needs them."""
    from skillforge.plugin_manager import load_plugins

    plugins = load_plugins()
    plugins.registry.check_clashes()  # `skillforge plugins` reads the registry itself, to show them
    return plugins


def cmd_run(args: argparse.Namespace) -> int:
    from skillforge.config import compose
    from skillforge.runner import Run

    plugins = _plugins()
    resolved = compose(plugins.registry, args.overrides)
    run_dir = Run(resolved, plugins).execute()
    if run_dir is None:  # a torchrun rank other than 0: rank 0 reports
        return 0
    summary = json.loads((run_dir / "summary.json").read_text())
    stats = {k: summary[k] for k in ("episodes", "success_rate", "mean_return") if k in summary}
    print(f"run finished: {json.dumps(stats)}", file=sys.stderr)
    if summary.get("trace"):
        print(f"rerun recording: {summary['trace']} (open with: skillforge view {run_dir})", file=sys.stderr)
    print(run_dir)
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    import dataclasses

    from omegaconf import OmegaConf

    from skillforge.config import compose, parse_overrides, without_learner
    from skillforge.env_factory import EnvFactory
    from skillforge.errors import ConfigError
    from skillforge.evaluation import EvalConfig, EvaluatesItself, evaluate, load_policy
    from skillforge.fields import check_ranges
    from skillforge.plugins.learners.policies.config import check_device

    plugins = _plugins()
    eval_keys = {f.name for f in dataclasses.fields(EvalConfig)}
    pairs = parse_overrides(args.overrides)
    if "run.root" in pairs:  # where evaluations are written, as for runs
        pairs["root"] = pairs.pop("run.root")
    refused = [k for k in pairs if k.startswith(("run.", "trace")) or k == "trace"]
    if refused:
        raise ConfigError(f"eval takes no {', '.join(refused)}: it runs trials= per case (not run.episodes) and traces "
                          "the first record= of them (record=0: none); run.root= (or root=) says where it writes")
    eval_overrides = [f"{k.removeprefix('eval.')}={v}" for k, v in pairs.items() if k.removeprefix("eval.") in eval_keys]
    overrides = [f"{k}={v}" for k, v in pairs.items() if k.removeprefix("eval.") not in eval_keys]
    try:
        eval_cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(EvalConfig),
                                                       OmegaConf.from_dotlist(eval_overrides)))
    except Exception as exc:
        raise ConfigError(f"eval option: {str(exc).splitlines()[0]}") from exc
    problems = check_ranges(eval_cfg, "eval")
    if problems:
        raise ConfigError("; ".join(problems).replace("eval.", ""))
    check_device(eval_cfg.device, "device")
    # loaded once here: a trained policy carries the config of the run that trained it
    policy = None if args.source == "random" else load_policy(args.source, plugins, device=eval_cfg.device)
    # a policy carries the config of its training run: its task, robot and reward are the default here
    trained = without_learner(policy.config, plugins.registry) if policy is not None and policy.config else None
    resolved = compose(plugins.registry, overrides, base_config=trained, need_learner=False)
    factory = EnvFactory(resolved.to_dict(), plugins=plugins)
    if isinstance(policy, EvaluatesItself):
        result, out = policy.evaluate(factory, eval_cfg)  # progress on stderr, --json on stdout
    else:
        result, out = evaluate(args.source, factory, eval_cfg, plugins=plugins, policy=policy)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print((out / "eval.md").read_text())
        print(f"table, JSON, chart and recording in {out}", file=sys.stderr)
    return 0


def _options(pairs: dict[str, str], dataclass_type, prefix: str) -> tuple[Any, list[str]]:
    """Split ``key=value`` pairs into the fields of ``dataclass_type`` (also as ``prefix.key``) and the rest."""
    import dataclasses

    from omegaconf import OmegaConf

    from skillforge.errors import ConfigError

    keys = {f.name for f in dataclasses.fields(dataclass_type)}
    ours, rest = [], []
    for key, value in pairs.items():
        name = key.removeprefix(prefix + ".")
        if name in keys:
            is_list = name in {f.name for f in dataclasses.fields(dataclass_type) if "tuple" in str(f.type)}
            if is_list and not value.startswith("["):
                value = f"[{value}]"  # views=iso,bottom
            ours.append(f"{name}={value}")
        else:
            rest.append(f"{key}={value}")
    try:
        options = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(dataclass_type), OmegaConf.from_dotlist(ours)))
    except Exception as exc:
        raise ConfigError(f"{prefix} option: {str(exc).splitlines()[0]}") from exc
    from skillforge.fields import check_ranges

    problems = check_ranges(options, prefix)
    if problems:
        raise ConfigError("; ".join(problems))
    return options, rest


def cmd_demos(args: argparse.Namespace) -> int:
    from skillforge.config import compose, parse_overrides
    from skillforge.demos.generate import DemosConfig, generate
    from skillforge.env_factory import EnvFactory

    plugins = _plugins()
    options, overrides = _options(parse_overrides(args.overrides), DemosConfig, "demos")
    resolved = compose(plugins.registry, overrides, need_learner=False)
    config = resolved.to_dict()
    out = generate(EnvFactory(config, plugins=plugins), config["select"]["task"], options, Path(config["run"]["root"]))
    print(out)
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    """The resolved config with help and the task's capabilities, or, for a policy source, its card."""
    from skillforge.config import compose, describe

    plugins = _plugins()
    if args.overrides and "=" not in args.overrides[0]:
        print(_describe_policy(args.overrides[0], plugins))
        return 0
    resolved = compose(plugins.registry, args.overrides)
    print(describe(resolved))
    print(_describe_capabilities(resolved))
    return 0


def _describe_capabilities(resolved) -> str:
    from skillforge.capabilities import CAPABILITIES, capabilities_of
    from skillforge.env_factory import build_env

    env = build_env(resolved)
    try:
        has = capabilities_of(env.unwrapped)
    finally:
        env.close()
    lines = [f"capabilities:  # of task '{resolved.selection['task']}' (skillforge.capabilities, docs/DESIGN.md)"]
    for name, (protocol, enables) in CAPABILITIES.items():
        lines.append(f"  {name}: {'yes' if has[name] else 'no'}  # {protocol.__name__}: {enables}")
    return "\n".join(lines)


def _describe_policy(source: str, plugins) -> str:
    """A policy's card (learner, iterations, provenance, view), its evaluation table and its training config."""
    import yaml

    from skillforge.eval_report import markdown_table
    from skillforge.evaluation import load_policy

    policy = load_policy(source, plugins)
    card = dict(getattr(policy, "card", None) or {"source": source})  # a policy may carry no card (hookspecs)
    evaluation = card.pop("evaluation", None)
    parts = [yaml.safe_dump({"policy": card}, sort_keys=False, default_flow_style=None, width=110).rstrip()]
    if evaluation:
        table = markdown_table(evaluation, evaluation.get("case_kind", "object"), evaluation.get("group_kind", "category"))
        parts += ["evaluation (stored in the file):", table.rstrip()]
    if policy.config:
        heading = "runs with (the training config, deployed_with applied)" if card.get("deployed_with") else \
            "trained with"
        parts.append(yaml.safe_dump({heading: policy.config}, sort_keys=False, default_flow_style=None,
                                    width=110).rstrip())
    return "\n".join(parts)


def cmd_list(args: argparse.Namespace) -> int:
    registry = _plugins().registry
    kind = KIND_PLURALS[args.kind]
    specs = registry.all(kind)
    if not specs:
        print(f"no {args.kind} registered")
    width = max((len(s.name) for s in specs), default=0)
    for spec in specs:
        print(f"{spec.name:<{width}}  {spec.description}  [{spec.plugin.name} from {spec.source}]")
    for plugin in registry.broken():
        print(f"(plugin '{plugin.name}' failed to load, it may have registered {args.kind}: {plugin.error})")
    return 0


def cmd_plugins(args: argparse.Namespace) -> int:
    from skillforge.plugin_manager import load_plugins

    registry = load_plugins().registry
    rows = []
    for plugin in registry.plugins:
        provides = [f"{s.kind}:{s.name}" for s in registry.registered_by(plugin.name)]
        rows.append({"name": plugin.name, "module": plugin.module, "distribution": plugin.distribution,
                     "status": "error" if plugin.error else "ok", "error": plugin.error, "registers": provides})
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    for row in rows:
        origin = f"{row['module']} ({row['distribution'] or 'not installed'})"
        if row["error"]:
            print(f"{row['name']}  BROKEN  {origin}: {row['error']}")
        else:
            print(f"{row['name']}  ok  {origin}: {', '.join(row['registers']) or 'hooks only'}")
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    from skillforge.runs import resolve_run_dir

    trace = resolve_run_dir(args.run) / "trace.rrd"
    if not trace.is_file():
        raise SkillforgeError(f"{trace} not found; the run was made with trace=false or did not finish")
    viewer = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    if not Path(viewer).is_file():
        raise SkillforgeError("the rerun viewer is not installed here; pip install rerun-sdk==0.41.*")
    bind = ["--bind", args.bind]  # what the viewer serves listens here only, unless the user says otherwise
    if args.web:
        print(f"serving the web viewer on http://{args.bind}:{args.port} (Ctrl-C stops it)", flush=True)
        return subprocess.call([viewer, "--web-viewer", "--web-viewer-port", str(args.port), *bind, str(trace)])
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        print(f"no display here: `skillforge view {args.run} --web` serves it to a browser on {args.bind}, or copy "
              f"{trace} to a machine with a display and run `rerun {trace.name}` (pip install rerun-sdk==0.41.*)")
        return 0
    return subprocess.call([viewer, *bind, str(trace)])


def cmd_inspect(args: argparse.Namespace) -> int:
    from skillforge.runs import resolve_run_dir
    from skillforge.tracing.reader import format_summary, summarize

    run_dir = resolve_run_dir(args.run)
    summary = summarize(run_dir / "trace.rrd")
    print(json.dumps(summary, indent=2) if args.json else format_summary(summary, run_dir))
    return 0


def cmd_new(args: argparse.Namespace) -> int:
    from pathlib import Path

    from skillforge.scaffold import new_task

    root = new_task(args.name, Path(args.dir), args.description)
    print(f"wrote the task plugin package {root}; next: pip install -e '{root}[dev]' && pytest {root}/tests "
          f"(then edit {root}/{args.name}/env.py into your task; docs/tasks.md explains each part)", file=sys.stderr)
    print(root)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="skillforge", description="Plugin-based robot skills for construction.")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a task with a learner: skillforge run task=reach learner=scripted")
    run.add_argument("overrides", nargs="*", help="key=value: task=, learner=, robot=, reward=, task.x=, seed=, config=")
    run.set_defaults(func=cmd_run)
    ev = sub.add_parser("eval", help="evaluate a policy per object: skillforge eval RUN task.objects=tools trials=100")
    ev.add_argument("source", help="a run directory, a checkpoint .pt, pretrained:NAME, or random")
    ev.add_argument("overrides", nargs="*", help="config overrides and eval options: trials=, workers=, record=, "
                                                 "baseline=, seed=, root=, device=, contexts=")
    ev.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    ev.set_defaults(func=cmd_eval)
    demos = sub.add_parser("demos", help="film demonstrations by a demonstrator other than the robot: "
                                         "skillforge demos task=tile n=75 views=iso,bottom")
    demos.add_argument("overrides", nargs="*", help="config overrides and demos options: n=, views=, frames=, "
                                                    "viewing_size=, validation=, seed=, workers=, fps=")
    demos.set_defaults(func=cmd_demos)
    show = sub.add_parser("show", help="print the fully resolved config with defaults, help and the task's "
                                       "capabilities; or a policy's card: skillforge show pretrained:grasp")
    show.add_argument("overrides", nargs="*", help="key=value overrides, or one policy source (run dir, .pt, "
                                                   "pretrained:NAME)")
    show.set_defaults(func=cmd_show)
    lst = sub.add_parser("list", help="list registered components of one kind")
    lst.add_argument("kind", choices=sorted(KIND_PLURALS))
    lst.set_defaults(func=cmd_list)
    plugins = sub.add_parser("plugins", help="list every plugin, where it came from and what it registers")
    plugins.add_argument("--json", action="store_true")
    plugins.set_defaults(func=cmd_plugins)
    view = sub.add_parser("view", help="open a run's trace.rrd in the Rerun viewer")
    view.add_argument("run")
    view.add_argument("--web", action="store_true", help="serve the web viewer (no display needed) and print its URL")
    view.add_argument("--bind", default="127.0.0.1", help="address the viewer's servers listen on (default: this "
                                                          "machine only)")
    view.add_argument("--port", type=int, default=9090, help="the web viewer's HTTP port")
    view.set_defaults(func=cmd_view)
    new = sub.add_parser("new", help="scaffold a plugin package: skillforge new task NAME [--dir DIR]")
    new.add_argument("kind", choices=["task"], help="what to scaffold")
    new.add_argument("name", help="the task's name, a lower-case identifier (also the Python package's)")
    new.add_argument("--dir", default=".", help="folder to write skillforge-NAME/ into (default: here)")
    new.add_argument("--description", default="", help="one line saying what the task is")
    new.set_defaults(func=cmd_new)
    inspect = sub.add_parser("inspect", help="summarize a run from its trace.rrd")
    inspect.add_argument("run")
    inspect.add_argument("--json", action="store_true")
    inspect.set_defaults(func=cmd_inspect)
    return parser


def _terminate_as_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def parse_command_line(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The subcommand's arguments; overrides may also come after its options (``eval RUN --json trials=100``),
    which argparse alone refuses once an option has ended the positional ``overrides``."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:
        if not hasattr(args, "overrides") or any(item.startswith("-") for item in extra):
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
        args.overrides = [*args.overrides, *extra]
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_command_line(argv)
    if threading.current_thread() is threading.main_thread():
        # `kill` and job schedulers send SIGTERM: end like Ctrl-C, so the run still writes its summary and curves
        signal.signal(signal.SIGTERM, _terminate_as_interrupt)
    try:
        return args.func(args)
    except SkillforgeError as exc:
        print(f"error: {exc}", file=sys.stderr)  # one line: SkillforgeError prints so
        return 2
    except Interrupted as exc:
        print(f"interrupted: {exc}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("interrupted at once: nothing was saved since the last checkpoint", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
