"""Re-export a format-1 policy file (written by learner=ppo before dagger was its own learner) as format 2.

The weights are copied tensor for tensor; what changes is what the file says about them: the learner that
made them (a run whose DAgger warm start was the whole run is learner=dagger's), each member's config in
today's layout (``task.cameras.*``, ``learner.actor.*``...), the view, and provenance. This is how the shipped
``pretrained:grasp`` and ``pretrained:grasp_tray`` became format 2; the format-1 originals are in git history:

    git show 7426b8e:plugins/learners/ppo/pretrained/grasp.pt > /tmp/grasp_v1.pt
    .venv/bin/python benchmarks/reexport_format1.py /tmp/grasp_v1.pt grasp.pt [--evaluation eval.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import torch

from skillforge.config import compose
from skillforge.errors import SkillforgeError
from skillforge.plugin_manager import Plugins, load_plugins
from skillforge.plugins.learners.dagger.config import from_warm_start
from skillforge.plugins.learners.policies.checkpoint import FORMAT, FORMAT_VERSION, load_file, plain, write_policy_file
from skillforge.plugins.learners.policies.export import EVALUATION_KEYS
from skillforge.plugins.learners.policies.networks import comparable
from skillforge.provenance import provenance


def todays_config(plugins: Plugins, old: dict[str, Any]) -> dict[str, Any]:
    """A format-1 member's run config as learner=dagger would write it today (composed, so validated)."""
    learner = old.get("learner") or {}
    if int(learner.get("warm_start_iterations") or 0) < int(learner.get("max_iterations") or 0):
        raise SkillforgeError("this member trained PPO after its warm start; it is two runs today, not re-exportable "
                              "as one learner's file")
    dagger = {**old, "select": {**old["select"], "learner": "dagger"}, "learner": from_warm_start(learner)}
    return compose(plugins.registry, [], base_config=dagger).to_dict()


def view_of(config: dict[str, Any]) -> dict[str, Any]:
    """The grasp task's view (``GraspEnv.view_config``): its cameras group, dotted."""
    return {f"cameras.{k}": v for k, v in config["task"]["cameras"].items() if k != "render"}


def reexport(source: Path, target: Path, evaluation: dict[str, Any] | None) -> Path:
    plugins = load_plugins()
    payload = load_file(source)
    meta = payload["skillforge"]
    if (meta.get("format"), meta.get("format_version")) != ("skillforge-ppo", 1):
        raise SkillforgeError(f"{source} is not a format-1 file")
    members = meta.get("members") or [{"config": meta["config"], "iteration": meta["iteration"],
                                        "exported_from": meta.get("exported_from")}]
    trained_as = {"learner": "ppo (format 1: learner.warm_start_iterations == max_iterations, DAgger only)",
                  "versions": {"skillforge-robotics": meta.get("skillforge_version"), "torch": meta.get("torch_version"),
                               "rsl-rl-lib": meta.get("rsl_rl_version")}, "commit": "not recorded (format 1)"}
    new_members = [{"exported_from": m.get("exported_from"), "iteration": m["iteration"],
                    "config": todays_config(plugins, m["config"]), "provenance": trained_as} for m in members]
    config = new_members[0]["config"]
    new_meta = {
        "format": FORMAT, "format_version": FORMAT_VERSION, "iteration": meta["iteration"], "learner": "dagger",
        "config": config, "learner_config": config["learner"], "model": comparable(meta["model"]),
        "spaces": meta["spaces"], "view": view_of(config), "env_steps": meta["env_steps"],
        "world_size": meta.get("world_size", 1), "history": meta["history"], "provenance": trained_as,
        "policy_only": True, "exported_from": meta.get("exported_from"), "export_provenance": provenance(),
        "reexported_from": f"{source.name} (format 1)",
    }
    file: dict[str, Any] = {"actor_state_dict": payload["actor_state_dict"]}
    if "member_state_dicts" in payload:
        file["member_state_dicts"] = payload["member_state_dicts"]
        new_meta.update(members=new_members, ensemble_rule=meta.get("ensemble_rule", "mean"))
    if evaluation is not None:
        new_meta["evaluation"] = {k: v for k, v in evaluation.items() if k in EVALUATION_KEYS}
    return write_policy_file(target, {**file, "skillforge": plain(new_meta)})


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path)
    parser.add_argument("target", type=Path)
    parser.add_argument("--evaluation", type=Path, help="an eval.json of this policy, kept in the file")
    args = parser.parse_args(argv)
    evaluation = json.loads(args.evaluation.read_text()) if args.evaluation else None
    try:
        print(reexport(args.source, args.target, evaluation))
    except SkillforgeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    old, new = torch.load(args.source, weights_only=True), torch.load(args.target, weights_only=True)
    keys = [k for k in ("actor_state_dict", "member_state_dicts") if k in old]
    same = all(_equal(old[k], new[k]) for k in keys)
    print(f"weights identical: {same}")
    return 0 if same else 1


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, list):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


if __name__ == "__main__":
    sys.exit(main())
