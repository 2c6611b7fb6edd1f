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
