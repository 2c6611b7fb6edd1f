"""Write a policy-only copy of a checkpoint (what ships as ``pretrained:NAME``):

    .venv/bin/python -m skillforge.plugins.learners.policies.export runs/grasp-dagger/<stamp> grasp.pt

The learner's training state (critic, optimizer) is dropped; the copy acts exactly like the original
but cannot be resumed. Several runs before the target make an ensemble, one file that acts with the
mean of their actions (the runs must share the task view and the network):

    .venv/bin/python -m skillforge.plugins.learners.policies.export runs/grasp-dagger/A runs/grasp-dagger/B grasp.pt

An ensemble source (a file or ``pretrained:NAME``) adds all its members: ``pretrained:grasp runs/grasp-dagger/C``.
``--evaluation eval.json`` (what ``skillforge eval`` wrote) puts that table into the file, for ``skillforge show``.
``--members 0`` keeps only those members (counted over all the sources'), to judge one member alone:

    .venv/bin/python -m skillforge.plugins.learners.policies.export pretrained:grasp member0.pt --members 0

``--task KEY=VALUE`` deploys the policy with a task key other than its training run's (not a camera key: the view
is what it learnt to see). The file's config, which eval and the skills build the task from, takes the value;
``deployed_with`` records the key, the value and the training value, and ``skillforge show`` prints it:

    .venv/bin/python -m skillforge.plugins.learners.policies.export pretrained:grasp grasp.pt \
        --task actions.grasp_height=0.0155

``--reward KEY=VALUE`` does the same for the reward section, which the file's task is built with (and which never
changes how the policy acts): a training run's translator file named by where it lay, say, renamed as the shipped
copy of the same file (``--reward translator=pretrained:tile-translator-open``).
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from pathlib import Path
from typing import Any

from skillforge.config import holder, parse_overrides
from skillforge.errors import CheckpointError, ConfigError, SkillforgeError
from skillforge.plugins.learners.policies.checkpoint import (
    plain,
    read_checkpoint,
    resolve_checkpoint,
    write_policy_file,
)
from skillforge.plugins.learners.policies.networks import comparable
from skillforge.plugins.learners.policies.policy import ENSEMBLE_RULES
from skillforge.provenance import provenance

EVALUATION_KEYS = ("source", "task", "cases", "case_kind", "group_kind", "trials", "seed", "success_rate", "ci95", "per_object",
                   "per_category", "per_case", "per_group", "per_view", "random_baseline")


def _origin(meta: dict[str, Any], path: Path) -> str:
    """The training run a file came from: a policy-only file re-exported (a table added, say) keeps its own."""
    return str(meta.get("exported_from") or path) if meta.get("policy_only") else str(path)


def export_policy(source: Path, target: Path, evaluation: dict[str, Any] | None = None) -> Path:
    """A policy-only copy of a checkpoint (actor weights and metadata)."""
    return export_ensemble([source], target, evaluation=evaluation)


def export_ensemble(sources: list[Path], target: Path, rule: str = "mean",
                    evaluation: dict[str, Any] | None = None, keep: list[int] | None = None,
                    deploy: dict[str, Any] | None = None) -> Path:
    """One policy-only file holding the actors of several runs of one recipe (seeds, say): it acts with the mean
    of their actions. The members must see the same observations, from the same task view, through the same
    network; the file's config and metadata are the first member's, and ``members`` lists each member's origin,
    iterations and config. A source that is an ensemble already adds all its members. ``rule`` is how they
    combine (``policy.EnsembleActor``); ``keep`` lists the members to write (all by default); ``deploy`` maps
    dotted task keys to the values the file's config takes instead of the training run's (``deployed_task``)."""
    if rule not in ENSEMBLE_RULES:
        raise CheckpointError(f"ensemble rule {rule!r} is not one of {', '.join(ENSEMBLE_RULES)}")
    payloads = [read_checkpoint(path, for_training=False) for path in sources]
    first = payloads[0]["skillforge"]
    for path, payload in zip(sources[1:], payloads[1:], strict=True):
        _check_member(path, payload["skillforge"], sources[0], first)
    members, state_dicts = [], []
    for path, payload in zip(sources, payloads, strict=True):
        meta = payload["skillforge"]
        if "member_state_dicts" in payload:
            members += meta["members"]
            state_dicts += payload["member_state_dicts"]
        else:
            members.append({"exported_from": _origin(meta, path), "iteration": meta["iteration"], "config": meta.get("config"),
                            "provenance": meta.get("provenance")})
            state_dicts.append(payload["actor_state_dict"])
    if keep is not None:
        outside = [k for k in keep if not 0 <= k < len(state_dicts)]
        if outside or not keep:
            raise CheckpointError(f"--members {','.join(map(str, keep))}: the sources hold {len(state_dicts)} "
                                  f"members, 0 to {len(state_dicts) - 1}")
        members, state_dicts = [members[k] for k in keep], [state_dicts[k] for k in keep]
    meta = {**first, "policy_only": True, "exported_from": _origin(first, sources[0]), "export_provenance": provenance()}
    if deploy:
        meta.update(deployed_task(meta, deploy))
        if any(not key.startswith("reward.") for key in deploy):
            meta.pop("evaluation", None)  # the source's table was measured with the training task's values
    if evaluation is not None:
        meta["evaluation"] = {k: v for k, v in evaluation.items() if k in EVALUATION_KEYS}
    file: dict[str, Any] = {"actor_state_dict": state_dicts[0]}
    if len(state_dicts) > 1:
        meta.update(members=members, ensemble_rule=rule)
        file["member_state_dicts"] = state_dicts
    else:
        meta.pop("members", None)
        meta.pop("ensemble_rule", None)
    return write_policy_file(target, {**file, "skillforge": plain(meta)})


DEPLOYABLE = ("task", "reward")  # the config sections a file may be deployed with other values of


def _changes_what_it_sees(meta: dict[str, Any], dotted: str) -> bool:
    """Whether a task key is one of the view the actor's images come from (the file's ``view``, or a camera
    section); an actor that reads no image (the tile policy reads proprioception) sees none of them."""
    in_view = dotted in (meta.get("view") or {}) or dotted.split(".")[0] in ("camera", "cameras")
    if not in_view or "spaces" not in meta:
        return in_view
    from skillforge.plugins.learners.policies.observations import layout_from_description

    actor = ((meta.get("model") or {}).get("obs_groups") or {}).get("actor")
    layout = layout_from_description(meta["spaces"])
    return layout.has_images(actor if actor is not None else layout.names)


def deployed_task(meta: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """``config`` with the task (or ``reward.``) keys changed and ``deployed_with`` saying from what (earlier
    deployments kept); an unknown key or a camera key is refused with the key named."""
    config = copy.deepcopy(meta.get("config") or {})
    deployed = dict(meta.get("deployed_with") or {})
    for key, value in changes.items():
        section, dotted = key.split(".", 1) if key.startswith(tuple(f"{d}." for d in DEPLOYABLE)) else ("task", key)
        node, leaf = holder(config.get(section) or {}, dotted)
        if node is None:
            raise CheckpointError(f"--{section} {dotted}: the policy's {section} config has no such key (skillforge "
                                  "show SRC prints the keys it was trained with)")
        if section == "task" and _changes_what_it_sees(meta, dotted):
            raise CheckpointError(f"--task {key}: a camera key changes what the policy sees; train it with the view "
                                  "it is to run with instead")
        name = f"{section}.{dotted}"
        trained = deployed.get(name, {}).get("trained_with", node[leaf])
        node[leaf] = value
        deployed[name] = {"value": value, "trained_with": trained}
    return {"config": config, "deployed_with": deployed}


def _acting(meta: dict[str, Any], key: str) -> Any:
    """``meta[key]`` as it bears on how a member acts: a model's exploration std is left out (members act with
    their means; PPO on top of DAgger starts from a narrower std than DAgger's)."""
    value = comparable(meta.get(key))
    if key == "model" and isinstance(value, dict):
        actor = dict(value.get("actor") or {})
        distribution = {k: v for k, v in (actor.get("distribution_cfg") or {}).items() if k != "init_std"}
        value = {**value, "actor": {**actor, "distribution_cfg": distribution}}
    return value


def _check_member(path: Path, meta: dict[str, Any], first_path: Path, first: dict[str, Any]) -> None:
    for key in ("spaces", "model"):
        if _acting(meta, key) != _acting(first, key):
            raise CheckpointError(f"ensemble member {path} has other {key} than {first_path}; members must be "
                                  "runs of one task view and one network (differing only in seed, say)")
    view, first_view = meta.get("view") or {}, first.get("view") or {}
    differ = sorted(key for key in set(view) | set(first_view) if view.get(key) != first_view.get(key))
    if differ:
        key = differ[0]
        raise CheckpointError(f"ensemble member {path} was trained with task.{key}={view.get(key)} where "
                              f"{first_path} has {first_view.get(key)}; members must see one task view (the "
                              "file's config, which eval and the policy skill check the view against, is the "
                              "first member's)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sources", nargs="+", help="run directories, checkpoint files or pretrained:NAME "
                                                    "(several: an ensemble)")
    parser.add_argument("target", type=Path, help="the .pt file to write")
    parser.add_argument("--rule", default="mean", choices=ENSEMBLE_RULES,
                        help="how an ensemble's members combine: their mean action, or the member action nearest "
                             "the others")
    parser.add_argument("--evaluation", type=Path, help="an eval.json of this policy, kept in the file")
    parser.add_argument("--members", help="comma-separated members to keep, counted from 0 over the sources' "
                                          "(default: all)")
    parser.add_argument("--task", action="append", default=[], metavar="KEY=VALUE",
                        help="deploy with this task key instead of the training run's (repeatable; recorded in the "
                             "file as deployed_with)")
    parser.add_argument("--reward", action="append", default=[], metavar="KEY=VALUE",
                        help="the file's reward section takes this value (repeatable; recorded as deployed_with)")
    args = parser.parse_args(argv)
    try:
        evaluation = json.loads(args.evaluation.read_text()) if args.evaluation else None
        keep = [int(k) for k in args.members.split(",")] if args.members else None
        deploy = {**_task_keys(args.task), **{f"reward.{k}": v for k, v in _task_keys(args.reward, "reward").items()}}
        print(export_ensemble([resolve_checkpoint(s) for s in args.sources], args.target, args.rule, evaluation,
                              keep, deploy))
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SkillforgeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


def _task_keys(pairs: list[str], option: str = "task") -> dict[str, Any]:
    """``--task`` (or ``--reward``) pairs split as overrides are, each value read as YAML (0.0155 a float, true a
    bool)."""
    import yaml

    try:
        return {key: yaml.safe_load(value) for key, value in parse_overrides(pairs).items()}
    except (ConfigError, yaml.YAMLError) as exc:
        raise ValueError(f"--{option}: {str(exc).splitlines()[0]}; write KEY=VALUE, e.g. --task "
                         "actions.grasp_height=0.0155") from exc


if __name__ == "__main__":
    sys.exit(main())

