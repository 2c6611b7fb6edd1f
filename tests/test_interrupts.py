"""Ctrl-C and SIGTERM: the first stops a training run after its iteration with a checkpoint and the resume command;
the second stops at once. Through the real CLI in its own process group, as a terminal sends it."""

import json
import os
import re
import shlex
import signal
import subprocess
import sys
import time

import pytest
import torch
from conftest import TINY_PPO, metric_rows

from skillforge.interrupts import StopRequests
from skillforge.plugins.learners.policies.checkpoint import read_checkpoint


def test_the_first_signal_is_a_request_and_the_second_stops_at_once():
    before = signal.getsignal(signal.SIGINT)
    with StopRequests(quiet=True) as stops:
        os.kill(os.getpid(), signal.SIGTERM)
        assert stops.requested == signal.SIGTERM
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)  # the handler runs between bytecodes; this is never reached in full
    assert signal.getsignal(signal.SIGINT) is before


def _start(args: list[str], root) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-m", "skillforge.cli", "run", *args, f"run.root={root}"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)  # its own process group: Ctrl-C reaches it and its workers only


def _wait_for_rows(root, count: int, proc: subprocess.Popen, timeout: float = 120.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        for metrics in root.glob("*/*/metrics.jsonl"):
            if len(metric_rows(metrics.parent)) >= count:
                return metrics.parent
        time.sleep(0.2)
    raise AssertionError("the run wrote no metrics in time")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_stopped_ppo_run_keeps_a_checkpoint_and_says_how_to_continue(tmp_path, sig):
    proc = _start([*TINY_PPO, "learner.max_iterations=100000", "learner.save_every=100000"], tmp_path)
    run_dir = _wait_for_rows(tmp_path, 2, proc)
    os.killpg(proc.pid, sig) if sig == signal.SIGINT else proc.send_signal(sig)  # Ctrl-C: the whole group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    line = err.strip().splitlines()[-1]
    assert line.startswith("interrupted: stopped after iteration"), err
    done = len(metric_rows(run_dir))
    checkpoint = read_checkpoint(run_dir / "checkpoints" / "latest.pt")
    assert checkpoint["skillforge"]["iteration"] == done and (run_dir / "checkpoints" / f"model_{done}.pt").exists()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["iterations"] == done and summary["stop_reason"] == "interrupted"
    assert not (run_dir / "error.txt").exists()  # a requested stop is no failure: no traceback to keep

    command = re.search(r"continue with: (.*)$", line).group(1)
    assert command == f"skillforge run config={run_dir}/config.yaml resume={run_dir}"
    again = subprocess.run([sys.executable, "-m", "skillforge.cli", *shlex.split(command)[1:],
                            f"learner.max_iterations={done + 1}", f"run.root={tmp_path}"],
                           check=False, capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stderr
    runs = sorted(p for p in tmp_path.glob("*/*") if p != run_dir)
    assert len(runs) == 1 and [r["iteration"] for r in metric_rows(runs[0])] == [done + 1], again.stderr


def test_a_resumed_ppo_run_goes_on_exactly_as_the_uninterrupted_one(tmp_path, capsys):
    """4 iterations straight against 2, then a resume for 2 more: the same metrics and the same weights, because
    the checkpoint holds the optimizer, the normalizer, torch's RNG and each env worker's episode so far."""
    from conftest import run_cli

    common = [*TINY_PPO, "learner.save_every=2", "learner.eval_episodes=0", "trace=false"]
    straight = run_cli(capsys, *common, "learner.max_iterations=4", f"run.root={tmp_path / 'a'}")
    first = run_cli(capsys, *common, "learner.max_iterations=2", f"run.root={tmp_path / 'b'}")
    resumed = run_cli(capsys, *common, "learner.max_iterations=4", f"resume={first}", f"run.root={tmp_path / 'b'}")
    keys = ("steps", "episodes", "success_rate", "mean_reward", "mean_episode_length", "losses", "action_std")
    tail = [{k: r[k] for k in keys} for r in metric_rows(straight)[2:]]
    assert tail == [{k: r[k] for k in keys} for r in metric_rows(resumed)]
    a = read_checkpoint(straight / "checkpoints" / "latest.pt")["actor_state_dict"]
    b = read_checkpoint(resumed / "checkpoints" / "latest.pt")["actor_state_dict"]
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("task", ["grasp", "tile"])
def test_a_worker_env_rebuilt_from_its_snapshot_is_where_the_original_was(task):
    """The resume's env half on the tasks with state beyond the RNG: the grasp task's object pool (drawn every
    few episodes) and the tile task's pooled contexts. A fresh env restored from a snapshot taken mid-episode,
    several episodes in, shows the same frame and steps on identically."""
    import numpy as np

    from skillforge.plugins.learners.policies.workers import Replayable
    from skillforge.testing import make_env

    overrides = {"grasp": ["task.objects.pool_episodes=3", "task.max_steps=4"],
                 "tile": ["task.start=under_cell", "task.release=seat", "task.context_pool=2", "task.max_steps=3"]}
    original = Replayable(make_env(task, *overrides[task]), 0)
    rng = np.random.default_rng(0)
    original.reset(seed=7)
    for _ in range(6):  # into a later episode, the grasp pool reused, as the vector env's autoreset does
        _, _, terminated, truncated, _ = original.step(rng.uniform(-1, 1, original.action_space.shape).astype(np.float32))
        if terminated or truncated:
            original.reset()
    snapshot = original.snapshot()
    copy = Replayable(make_env(task, *overrides[task]), 0)
    obs, _ = copy.restore({0: snapshot})
    here = original.unwrapped.observe()
    assert all(np.array_equal(obs[k], here[k]) for k in here)
    action = rng.uniform(-1, 1, original.action_space.shape).astype(np.float32)
    a, b = original.step(action), copy.step(action)
    assert all(np.array_equal(a[0][k], b[0][k]) for k in a[0]) and a[1:4] == b[1:4]


def test_a_full_disk_stops_the_run_in_one_line_and_leaves_no_half_written_file(tmp_path):
    """The disk cannot take a checkpoint (a file-size limit on the run's process: the kernel's own EFBIG, as a
    full disk's ENOSPC): the run stops with one line naming the directory, writes its summary, and leaves no
    half-written file (checkpoints are written to a temporary name and renamed, so earlier ones stay whole)."""
    import json
    import resource

    def limit_file_size():  # this tiny run's checkpoints are ~2.2 MB, its other files far smaller
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (1_000_000, 1_000_000))

    run = subprocess.run([sys.executable, "-m", "skillforge.cli", "run", *TINY_PPO, "learner.max_iterations=4",
                          "learner.save_every=1", "learner.eval_episodes=0", "trace=false", f"run.root={tmp_path}"],
                         capture_output=True, text=True, timeout=300, preexec_fn=limit_file_size, check=False)
    assert run.returncode == 2, run.stderr
    line = run.stderr.strip().splitlines()[-1]
    assert line.startswith("error: could not write the checkpoint of iteration 1") and "File too large" in line, line
    (run_dir,) = tmp_path.glob("reach-ppo/*")
    assert json.loads((run_dir / "summary.json").read_text())["status"] == "failed"
    assert not list(run_dir.rglob(".*tmp-*")) and not list((run_dir / "checkpoints").iterdir())


def test_a_stopped_translator_run_keeps_its_best_weights_and_says_how_to_judge_them(tmp_path):
    proc = _start(["task=tile", "learner=context_translation", "learner.demos_n=3", "learner.demos_validation=1",
                   "learner.train.steps=100000", "learner.validate_every=2", "learner.train.log_every=2",
                   "learner.eval_contexts=2", "learner.workers=0", "learner.progress=false", "trace=false"], tmp_path)
    deadline = time.monotonic() + 240
    while not list(tmp_path.glob("*/*/checkpoints/translator.pt")) and time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    line = err.strip().splitlines()[-1]
    assert line.startswith("interrupted: stopped after training step") and "skillforge eval" in line, err
    (run_dir,) = tmp_path.glob("tile-context_translation/*")
    assert line.endswith(f"continue with: skillforge run config={run_dir}/config.yaml resume={run_dir}"), line
    assert (run_dir / "checkpoints" / "training_state.pt").is_file()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["steps"] < 100000
    from skillforge.plugins.learners.context_translation.checkpoint import read_translator_file

    assert read_translator_file(run_dir / "checkpoints" / "translator.pt")["step"] >= 2
