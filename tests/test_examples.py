"""Every example runs: the brick-course plugin package installed as a user would, and the plot script."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PICK_AND_LAY = ("move_to(above=brick, height=0.12) > move_to(above=brick, height=0.03) > "
                "close_gripper(require_object=true) > lift(0.15) > place(at=slot, height=0.035, release=false) > "
                "tap_down(0.005) > open_gripper > retreat(0.1)")


@pytest.fixture(scope="module")
def plugin_site(tmp_path_factory) -> Path:
    """pip-install examples/brick_course (no deps, no network) into a folder put on PYTHONPATH."""
    site = tmp_path_factory.mktemp("site")
    source = tmp_path_factory.mktemp("source") / "brick_course"  # a copy: pip's build/ stays out of the repo
    shutil.copytree(ROOT / "examples" / "brick_course", source, ignore=shutil.ignore_patterns("build", "*.egg-info"))
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                    "--target", str(site), str(source)], check=True, timeout=300, cwd=source.parent)
    return site


def skillforge(site: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(site)}
    proc = subprocess.run([sys.executable, "-m", "skillforge.cli", *args], capture_output=True, text=True, env=env,
                          timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr
    return proc


def test_the_installed_plugin_is_listed_with_its_distribution(plugin_site):
    out = skillforge(plugin_site, "list", "tasks").stdout
    assert "brick_course" in out and "skillforge-brick-course 0.1.0" in out
    assert "tap_down" in skillforge(plugin_site, "list", "skills").stdout
    assert "brick_alignment" in skillforge(plugin_site, "list", "rewards").stdout


def test_composed_skills_lay_the_brick_and_the_recording_shows_the_spans(plugin_site, tmp_path):
    proc = skillforge(plugin_site, "run", "task=brick_course", "learner=skills", f"skills={PICK_AND_LAY}",
                      "episodes=2", f"run.root={tmp_path}", "learner.progress=false")
    run_dir = Path(proc.stdout.strip().splitlines()[-1])
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["success_rate"] == 1.0 and summary["composition_outcomes"] == ["success", "success"]
    inspected = json.loads(skillforge(plugin_site, "inspect", str(run_dir), "--json").stdout)
    assert inspected["skill_durations"]["tap_down"]["count"] == 2
    assert inspected["skill_durations"]["tap_down"]["mean_steps"] >= 2  # it pressed before the release
    assert {s["outcome"] for s in inspected["skills"]} == {"success"}
    png = tmp_path / "plot.png"
    subprocess.run([sys.executable, str(ROOT / "examples" / "plot_trace.py"), str(run_dir), "--out", str(png)],
                   check=True, timeout=120)
    assert png.stat().st_size > 10_000


def test_a_task_outside_the_core_gets_scripted_eval_and_its_capabilities_through_the_protocols(plugin_site, tmp_path):
    proc = skillforge(plugin_site, "run", "task=brick_course", "learner=scripted", "episodes=2", f"run.root={tmp_path}",
                      "learner.progress=false", "trace=false")
    summary = json.loads((Path(proc.stdout.strip().splitlines()[-1]) / "summary.json").read_text())
    assert summary["success_rate"] == 1.0  # the example's expert lays the brick
    result = json.loads(skillforge(plugin_site, "eval", "random", "task=brick_course", "trials=2", "workers=0",
                                   f"root={tmp_path}", "--json").stdout)
    assert result["per_case"]["all"]["trials"] == 2  # no EvaluationCases: one case
    shown = skillforge(plugin_site, "show", "task=brick_course", "learner=scripted").stdout
    assert "expert: yes" in shown and "approach_yaws: yes" in shown and "evaluation_cases: no" in shown


def test_the_custom_reward_is_the_default_and_checked_against_the_task(plugin_site, tmp_path):
    out = skillforge(plugin_site, "show", "task=brick_course", "learner=skills", "skills=open_gripper").stdout
    assert "reward: brick_alignment" in out and "success_bonus: 10.0" in out


def test_the_plugin_task_trains_with_ppo(plugin_site, tmp_path):
    proc = skillforge(plugin_site, "run", "task=brick_course", "learner=ppo", "learner.num_envs=1",
                      "learner.rollout_steps=32", "learner.max_iterations=2", "learner.eval_episodes=1",
                      "learner.progress=false", "task.max_steps=16", f"run.root={tmp_path}")
    run_dir = Path(proc.stdout.strip().splitlines()[-1])
    assert (run_dir / "checkpoints" / "latest.pt").is_file() and (run_dir / "learning_curve.png").is_file()
    rows = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
    assert [r["iteration"] for r in rows if "iteration" in r] == [1, 2]


def test_the_grasp_recipe_is_what_trained_the_shipped_checkpoint():
    """examples/grasp_tools.yaml and pretrained:grasp must not drift apart: the shipped policy is seeds 0-5 of the
    recipe (README, docs/RESULTS.md), so every key the recipe sets is the value each member's training run had."""
    import yaml

    from skillforge.evaluation import load_policy
    from skillforge.plugin_manager import load_plugins
    from skillforge.plugins.learners.policies.checkpoint import read_checkpoint, resolve_checkpoint

    recipe = yaml.safe_load((ROOT / "examples" / "grasp_tools.yaml").read_text())
    meta = read_checkpoint(resolve_checkpoint("pretrained:grasp"), for_training=False)["skillforge"]
    members = meta.get("members") or [meta]  # an ensemble's members, or the one run
    import copy

    deployed = copy.deepcopy(members[0]["config"])  # the file runs with the training config but for deployed_with
    for key, change in meta.get("deployed_with", {}).items():
        *parents, leaf = key.split(".")
        node = deployed
        for part in parents:
            node = node[part]
        assert node[leaf] == change["trained_with"]
        node[leaf] = change["value"]
    assert meta["learner"] == "dagger" and load_policy("pretrained:grasp", load_plugins()).config == deployed
    assert sorted(member["config"]["seed"] for member in members) == [0, 1, 2, 3, 4, 5]

    def leaves(section, prefix=""):
        for key, value in section.items():
            if isinstance(value, dict):
                yield from leaves(value, f"{prefix}{key}.")
            else:
                yield f"{prefix}{key}", value

    for member in members:
        trained = member["config"]
        assert trained["select"]["task"] == recipe["select"]["task"]
        assert trained["select"]["learner"] == recipe["select"]["learner"]
        # the wall-time budget may differ as long as it stopped none of them
        assert member["iteration"] == recipe["learner"]["max_iterations"]
        for section in ("task", "learner"):
            for key, value in leaves(recipe[section]):
                if key != "max_wall_time_s":
                    got = trained[section]
                    for part in key.split("."):
                        got = got[part]
                    assert got == value, f"{section}.{key}: recipe {value}, checkpoint {got}"


def test_the_tile_recipe_is_what_trained_the_shipped_tile_policy():
    """examples/tile_install.yaml and pretrained:tile-install must not drift apart: every key the recipe sets is the
    value the file runs with (its training run's, with deployed_with applied), but for the two it says differ."""
    import yaml

    from skillforge.config import dotted_leaves
    from skillforge.plugins.learners.policies.checkpoint import read_checkpoint, resolve_checkpoint

    recipe = yaml.safe_load((ROOT / "examples" / "tile_install.yaml").read_text())
    meta = read_checkpoint(resolve_checkpoint("pretrained:tile-install"), for_training=False)["skillforge"]
    trained = meta["config"]
    assert trained["select"] == {**recipe["select"], "robot": "iiwa14"}
    assert set(meta["deployed_with"]) == {"task.views.names", "reward.translator"}
    assert meta["deployed_with"]["task.views.names"]["trained_with"] == ["bottom"]  # the reward's camera alone
    said = {"learner.max_wall_time_s",  # trained for 3600 s and resumed for 3300 s (docs/lab/tile-rl.md)
            "task.views.episode_view"}  # random of one view, [bottom]: the bottom view's, as `first` of [bottom, iso]
    for section in ("task", "learner", "reward"):
        for key, value in dotted_leaves(recipe[section]).items():
            got = trained[section]
            for part in key.split("."):
                got = got[part]
            if f"{section}.{key}" not in said:
                value = float(value) if isinstance(got, float) else value  # PyYAML reads 1.0e9 as a string
                assert got == value, f"{section}.{key}: recipe {value}, the shipped policy {got}"
    assert trained["task"]["views"]["episode_view"] == "random" and trained["learner"]["max_wall_time_s"] == 3300


def test_the_ensemble_script_trains_a_member_per_seed_and_exports_them_as_one_policy(tmp_path):
    from skillforge.evaluation import load_policy
    from skillforge.plugin_manager import load_plugins
    from skillforge.plugins.learners.policies.checkpoint import read_checkpoint

    script, target = ROOT / "examples" / "train_grasp_ensemble.sh", tmp_path / "ensemble.pt"
    tiny = ("learner.max_iterations=1 learner.rollout_steps=8 learner.num_envs=1 learner.updates=2 "
            "learner.eval_episodes=1 learner.progress=false")
    env = {**os.environ, "SKILLFORGE_BIN": str(Path(sys.executable).parent),
           "SKILLFORGE_OVERRIDES": f"{tiny} run.root={tmp_path / 'runs'}"}
    subprocess.run(["bash", str(script), str(target), "0", "1"], env=env, check=True, timeout=600,
                   capture_output=True)
    members = read_checkpoint(target, for_training=False)["skillforge"]["members"]
    assert [m["config"]["seed"] for m in members] == [0, 1]
    policy = load_policy(str(target), load_plugins())
    assert policy.config["task"]["actions"]["grasp_height"] == 0.0155  # deployed as pretrained:grasp is
    assert [m["config"]["task"]["actions"]["grasp_height"] for m in members] == [0.018, 0.018]  # trained at 18 mm
    assert policy.actor(policy.layout.zeros(2)).shape == (2, 3)  # the mean of the two members' actions
    usage = subprocess.run(["bash", str(script)], capture_output=True, text=True, check=False)
    assert usage.returncode == 2 and "usage: bash examples/train_grasp_ensemble.sh OUT.pt" in usage.stderr
    twice = subprocess.run(["bash", str(script), str(tmp_path / "x.pt"), "3", "3"], capture_output=True, text=True,
                           check=False)
    assert twice.returncode == 2 and "each seed once" in twice.stderr


def test_the_second_stage_recipe_starts_ppo_from_the_shipped_dagger_policy():
    """examples/grasp_tools_ppo.yaml has the recipe's task and actor keys, so learner.init accepts its policy."""
    from skillforge.config import compose
    from skillforge.env_factory import build_env
    from skillforge.plugin_manager import load_plugins
    from skillforge.plugins.learners.policies.init import load_init, read_init
    from skillforge.plugins.learners.policies.networks import actor_model
    from skillforge.plugins.learners.policies.observations import ObservationLayout
    from skillforge.plugins.learners.policies.policy import build_actor

    cfg = compose(load_plugins().registry, [f"config={ROOT / 'examples' / 'grasp_tools_ppo.yaml'}",
                                            "init=pretrained:grasp", "learner.init_member=0"])
    env = build_env(cfg)
    try:
        layout = ObservationLayout.from_space(env.observation_space)
        state = read_init(cfg.learner, layout, 3)
    finally:
        env.close()
    actor = build_actor(actor_model(cfg.learner.actor, layout, 3), layout, "cpu")
    load_init(actor, state, cfg.learner.actor.init_std)  # strict: every tensor fits
    assert abs(float(actor.distribution.std_param.mean()) - 0.15) < 1e-6


def test_the_tile_chain_films_translates_trains_and_evaluates_from_one_script(tmp_path):
    """examples/tile_chain.sh, at toy sizes: each stage's run lands under OUT_DIR and eval.json is the eval's."""
    script = ROOT / "examples" / "tile_chain.sh"
    env = {**os.environ, "SKILLFORGE_BIN": str(Path(sys.executable).parent), "DEMOS_N": "4", "DEMOS_VALIDATION": "1",
           "TRANSLATOR_STEPS": "4", "EVAL_TRIALS": "1", "EVAL_SEED": "5",
           "SKILLFORGE_TASK": "task.context_pool=2",
           "TRANSLATOR_KEYS": "learner.validate_every=4 learner.eval_contexts=0 learner.progress=false "
                              "learner.train.batch_size=4",
           "POLICY_KEYS": "learner.max_iterations=1 learner.rollout_steps=16 learner.num_envs=1 "
                          "learner.eval_episodes=0 learner.progress=false"}
    subprocess.run(["bash", str(script), str(tmp_path / "chain")], env=env, check=True, timeout=900,
                   capture_output=True)
    report = json.loads((tmp_path / "chain" / "eval.json").read_text())
    assert report["trials"] == 1 and set(report["per_view"]) == {"iso", "bottom"}
    assert 0.0 <= report["success_rate"] <= 1.0 and "random" in json.dumps(report)
    runs = sorted(p.parent.parent.name for p in (tmp_path / "chain").glob("*/*/config.yaml"))
    assert runs == ["tile-context_translation", "tile-ppo"], runs
    usage = subprocess.run(["bash", str(script)], capture_output=True, text=True, check=False)
    assert usage.returncode == 2 and "usage: bash examples/tile_chain.sh OUT_DIR" in usage.stderr
