import json
from pathlib import Path

import pytest

from skillforge.cli import main
from skillforge.eval_report import summarize_outcomes, wilson_interval


def test_wilson_interval_matches_known_values():
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson_interval(100, 100) == pytest.approx((0.9630, 1.0), abs=1e-4)


def test_headline_rate_is_the_mean_over_objects_and_categories_pool_trials():
    result = summarize_outcomes({"hammer": [True] * 3 + [False], "wrench": [True, False]},
                                {"hammer": "rod", "wrench": "rod"}, "object", "category")
    assert result["success_rate"] == pytest.approx((0.75 + 0.5) / 2)
    assert result["per_category"]["rod"]["successes"] == 4 and result["per_category"]["rod"]["trials"] == 6
    assert result["ci95"] == pytest.approx(wilson_interval(4, 6), abs=1e-4)  # every trial pooled


def _eval(capsys, *args):
    assert main(["eval", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_eval_writes_table_json_chart_and_recording(tmp_path, capsys):
    result = _eval(capsys, "random", "task=reach", "trials=2", "workers=0", f"root={tmp_path}")
    out = tmp_path / "eval-reach-random"
    (run_dir,) = out.iterdir()
    for name in ("eval.json", "eval.md", "eval.png", "trace.rrd"):
        assert (run_dir / name).is_file(), name
    assert result["per_case"]["all"]["trials"] == 2
    assert set(result) >= {"success_rate", "ci95", "per_case", "per_group"}


def test_trials_are_seeded_so_worker_processes_give_the_same_outcomes(tmp_path, capsys):
    local = _eval(capsys, "random", "task=reach", "trials=8", "workers=0", "record=0", "baseline=false",
                  f"root={tmp_path}", "task.max_steps=20", "task.success_radius=0.09")
    pooled = _eval(capsys, "random", "task=reach", "trials=8", "workers=2", "record=0", "baseline=false",
                   f"root={tmp_path}", "task.max_steps=20", "task.success_radius=0.09")
    trials = local["trials_by_case"]["all"]
    assert trials == pooled["trials_by_case"]["all"] and len(trials) == 8  # trial by trial, not only the counts
    assert 0 < sum(trials) < 8, trials  # outcomes that vary by seed: a worker ignoring its seed would show


def test_untraced_trials_build_no_reward_plugin_and_see_what_the_learned_reward_env_sees():
    """An evaluation's untraced trials read success alone: their env (as a worker unpickles its factory) has no
    reward plugin, so no translator, and from the same seed and actions it steps to the same observations, flags and
    success as the env with the recipe's learned reward."""
    import pickle

    import numpy as np

    from skillforge.config import compose
    from skillforge.env_factory import EnvFactory
    from skillforge.plugin_manager import load_plugins

    plugins = load_plugins()
    config = compose(plugins.registry, ["config=examples/tile_install.yaml", "task.views.names=[bottom]",
                                        "task.max_steps=5"], need_learner=False)
    factory = EnvFactory(config.to_dict(), plugins=plugins)
    learned, plain = factory(0), pickle.loads(pickle.dumps(factory.success_only()))(0)
    assert learned.unwrapped.reward_fn is not None and plain.unwrapped.reward_fn is None
    rng = np.random.default_rng(0)
    seen = [env.reset(seed=10_000)[0] for env in (learned, plain)]
    for _ in range(5):
        assert seen[0].keys() == seen[1].keys()
        assert all(np.array_equal(seen[0][k], seen[1][k]) for k in seen[0]), "the reward changed what the env sees"
        action = rng.uniform(-1, 1, 7).astype(np.float32)
        steps = [env.step(action) for env in (learned, plain)]
        assert steps[0][2:4] == steps[1][2:4] and steps[0][4]["success"] == steps[1][4]["success"]
        seen = [step[0] for step in steps]
    for env in (learned, plain):
        env.close()


def test_unknown_policy_source_is_a_clear_error(capsys):
    assert main(["eval", "nonexistent-run-dir", "task=reach", "trials=1"]) == 2
    assert "no plugin can load a policy from 'nonexistent-run-dir'" in capsys.readouterr().err


def test_eval_on_the_tools_gives_a_row_per_test_tool_with_its_category(tmp_path, capsys):
    result = _eval(capsys, "random", "task=grasp", "task.objects=tools", "trials=2", "workers=0", "record=1",
                   "baseline=false", f"root={tmp_path}")
    assert set(result["per_object"]) == {"hammer", "pipe", "scissors", "clamp", "rebar", "cordless_drill"}
    assert {r["category"] for r in result["per_object"].values()} == {
        "rod", "cylindrical", "flat", "clamp", "slender", "drill"}
    assert all(r["trials"] == 2 for r in result["per_object"].values())
    table = (tmp_path / "eval-grasp-random").glob("*/eval.md").__next__().read_text()
    assert "| hammer | rod | 2 |" in table


def test_an_eval_recording_names_each_trial_says_which_it_holds_and_ends_with_the_table(tmp_path, capsys):
    from skillforge.tracing.reader import read_entity, summarize

    result = _eval(capsys, "random", "task=reach", "trials=3", "workers=0", "record=2", "baseline=false",
                   f"root={tmp_path}")
    trace = result["recording"]
    assert trace.endswith("trace.rrd") and result["recorded_trials"] == 2
    summary = summarize(trace)
    assert summary["episodes"] == 2 and summary["notes"][0].startswith("recorded: the first 2 trial(s)")
    texts = [r["TextLog:text"][0] for r in read_entity(trace, "events") if r.get("TextLog:text")]
    assert "episode 1 start: case all (group all), seed 10001" in texts
    table = read_entity(trace, "events/summary")[0]["TextDocument:text"][0]
    assert "| all |" in table and "3" in table  # all three trials, not only the recorded two


RESULTS_TABLE = {  # docs/RESULTS.md, pretrained:grasp: successes of 100 seeded trials per tool
    "hammer": 98, "pipe": 100, "scissors": 99, "clamp": 100, "rebar": 100, "cordless_drill": 78}
# the same seeds replayed with exactly these versions give exactly these counts on the CPU they were replayed on:
# the floating-point paths differ between processors, and a trajectory near a grasp's edge with them. The table is
# the file as deployed since 24 December 2026 (the grasp at 15.5 mm), measured on an AMD EPYC; the file as it was
# before (18 mm) replayed 98 / 100 / 100 / 99 / 100 / 77 where it was measured and clamp 99, drill 76 on an AMD EPYC.
MEASURED_ON = {"mujoco": "4.1.0", "daqp": "0.11.0", "qpsolvers": "4.13.0"}
REPLAYS = {"AMD EPYC": {"hammer": 98, "pipe": 100, "scissors": 99, "clamp": 100, "rebar": 100, "cordless_drill": 78}}


def _cpu_model() -> str:
    try:
        return next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                    if line.startswith("model name"))
    except (OSError, StopIteration):
        return ""


@pytest.mark.slow
def test_the_shipped_checkpoint_reproduces_its_results_table_within_the_intervals(tmp_path, capsys):
    """Each tool's reproduced rate lies in the 95 % Wilson interval of its published count, one trial either side
    always allowed. The trials are seeded, but a dependency release (the simulator, the IK's QP solver) may move
    a trajectory and so a trial: in December 2026 a fresh install moved the clamp from 99 to 100 and the
    scissors from 100 to 99."""
    from skillforge.eval_report import wilson_interval

    result = _eval(capsys, "pretrained:grasp", "task.objects=tools", "trials=100", "workers=2", "record=0",
                   "baseline=false", f"root={tmp_path}")
    from importlib.metadata import version

    replay = next((counts for cpu, counts in REPLAYS.items() if _cpu_model().startswith(cpu)), None)
    if replay and all(version(p) == v for p, v in MEASURED_ON.items()):  # where it was measured: trial for trial
        assert {t: r["successes"] for t, r in result["per_object"].items()} == replay
    for tool, published in RESULTS_TABLE.items():
        lo, hi = wilson_interval(published, 100)
        lo, hi = min(lo, (published - 1) / 100), max(hi, (published + 1) / 100)
        assert lo <= result["per_object"][tool]["success_rate"] <= hi, (tool, published)


def test_an_evaluation_says_what_it_is_about_to_run_and_how_to_run_less_when_it_is_long():
    """A policy's own training family is the default set: hundreds of objects at 100 trials each is hours, so the
    line before the bar counts the episodes and names the keys that cut them."""
    from skillforge.capabilities import EvalCase, EvalPlan
    from skillforge.evaluation import EvalConfig, what_runs

    def plan(n: int) -> EvalPlan:
        return EvalPlan(cases=tuple(EvalCase(name=f"o{i}", group="g") for i in range(n)), case_kind="object",
                        description="objects `random`")

    short = what_runs(plan(6), EvalConfig(trials=100), policies=2)
    assert short == ("evaluating objects `random`: 6 objects x 100 trials x 2 (the random policy beside) = "
                     "1200 episodes")
    long = what_runs(plan(300), EvalConfig(trials=100), policies=1)
    assert "300 objects x 100 trials = 30000 episodes" in long
    assert long.endswith("(fewer: trials=N, baseline=false, task.objects=SET)")
