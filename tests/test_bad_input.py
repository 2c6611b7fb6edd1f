"""Bad input, as a new user types it: each is refused with one line naming the key (exit 2), and writes nothing."""

import pytest

from skillforge.cli import main

CASES = [
    (["run", "task=reach", "learner=scripted", "task.physics.timestep=0"], "task.physics.timestep=0.0 must be > 0"),
    (["run", "task=reach", "learner=scripted", "seed=-1"], "seed=-1 must be a whole number >= 0"),
    (["run", "task=reach", "learner=scripted", "seed=1.5"], "seed=1.5 must be a whole number >= 0"),
    (["run", "task=reach", "learner=scripted", "task.target_low=[0.9,0.9,0.9]"], "must not exceed task.target_high"),
    (["run", "task=reach", "learner=scripted", "run.episodes=0"], "run.episodes=0 must be >= 1"),
    (["run", "task=reach", "learner=scripted", "task.max_steps=-5"], "task.max_steps=-5 must be >= 1"),
    (["run", "task=reach", "learner=scripted", "task.control_dt=0"], "task.control_dt=0.0 must be > 0"),
    (["run", "task=reach", "learner=ppo", "learner.algorithm.learning_rate=-1"], "learning_rate=-1.0 must be > 0"),
    (["run", "task=reach", "learner=ppo", "learner.algorithm.gamma=2"], "gamma=2.0 must be <= 1"),
    (["run", "task=reach", "learner=ppo", "learner.algorithm.minibatch_size=0"], "minibatch_size=0 must be >= 1"),
    (["run", "task=reach", "learner=ppo", "learner.algorithm.num_epochs=0"], "num_epochs=0 must be >= 1"),
    (["run", "task=reach", "learner=ppo", "learner.rollout_steps=0"], "rollout_steps=0 must be >= 1"),
    (["run", "task=reach", "learner=ppo", "learner.actor.init_std=-1"], "init_std=-1.0 must be > 0"),
    (["run", "task=reach", "learner=ppo", "learner.max_iterations=-1"], "learner.max_iterations=-1 must be >= 1"),
    (["run", "task=reach", "learner=ppo", "learner.device=tpu"], "learner.device=tpu is unknown"),
    (["run", "task=grasp", "learner=scripted", "task.objects.count=1000"], "the tray holds at most 20"),
    (["run", "task=grasp", "learner=skills", "skills=lift(-5)"], "lift.height=-5.0 must be > 0"),
    (["run", "task=grasp", "learner=skills", "skills=retry(lift, n=0)"], "n=0 must be a whole number >= 1"),
    (["run", "task=tile", "learner=scripted", "task.release=drop"], "task.release='drop' is not one of"),
    (["run", "task=grasp", "learner=scripted", "task.objects.set="], "task.objects.set= has no value; give it one"),
    (["eval", "pretrained:grasp", "trials=0"], "trials=0 must be >= 1"),
    (["eval", "pretrained:grasp", "run.episodes=3"], "eval takes no run.episodes"),
]


@pytest.mark.parametrize(("argv", "message"), CASES, ids=[" ".join(a[1:]) for a, _ in CASES])
def test_bad_input_is_refused_in_one_line_and_writes_nothing(argv, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    root = [f"run.root={tmp_path / 'runs'}"]
    assert main([*argv, *root]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "runs").exists() and list(tmp_path.iterdir()) == []


def test_a_mesh_file_that_is_no_mesh_is_refused_saying_so(tmp_path, capsys):
    (tmp_path / "thing.obj").write_bytes(b"garbage\x00\xff not a mesh\n")
    assert main(["run", "task=grasp", "learner=scripted", f"task.objects.set=dir:{tmp_path}",
                 f"run.root={tmp_path / 'runs'}"]) == 2
    err = capsys.readouterr().err
    assert "neither a binary mesh trimesh reads nor UTF-8 text" in err and "charset" not in err


def test_a_run_root_that_is_a_file_and_a_config_file_that_is_not_text_are_refused(tmp_path, capsys):
    (tmp_path / "afile").write_text("")
    assert main(["run", "task=reach", "learner=scripted", f"run.root={tmp_path / 'afile'}"]) == 2
    assert "holds a file where a folder must be" in capsys.readouterr().err
    (tmp_path / "bad.yaml").write_bytes(b"select:\n  task: reach\n\xff\xfe\n")
    assert main(["run", f"config={tmp_path / 'bad.yaml'}"]) == 2
    assert "is not UTF-8 text" in capsys.readouterr().err


@pytest.fixture
def unwritable(tmp_path):
    """A directory no file can be created in: read-only for a user, immutable (chattr +i) for root, whom
    permissions do not stop."""
    import os
    import shutil
    import subprocess

    folder = tmp_path / "locked"
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    if shutil.which("chattr") is None or subprocess.run(["chattr", "+i", str(folder)], capture_output=True, check=False).returncode:
        pytest.skip("running as root on a file system without chattr +i: nothing here is unwritable")
    try:
        yield folder
    finally:
        subprocess.run(["chattr", "-i", str(folder)], check=False)


@pytest.mark.parametrize("argv", [["run", "task=reach", "learner=scripted", "trace=false"],
                                  ["eval", "random", "task=reach", "trials=1", "workers=0", "baseline=false"]],
                         ids=["run", "eval"])
def test_an_unwritable_run_root_is_refused_in_one_line(argv, unwritable, capsys):
    assert main([*argv, f"run.root={unwritable / 'runs'}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and str(unwritable) in err, err
    assert list(unwritable.iterdir()) == []
