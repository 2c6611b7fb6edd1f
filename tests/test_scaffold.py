"""``skillforge new task NAME`` writes a package that installs, registers and passes its own tests."""

import os
import subprocess
import sys

import pytest

from skillforge.cli import main
from skillforge.errors import ConfigError
from skillforge.scaffold import new_task


def test_a_new_task_package_installs_and_its_tests_pass(tmp_path, capsys):
    assert main(["new", "task", "screw_touch", "--dir", str(tmp_path), "--description", "touch a screw and hold"]) == 0
    root = tmp_path / "skillforge-screw_touch"
    assert capsys.readouterr().out.strip() == str(root)
    assert {p.name for p in root.rglob("*.py")} == {"__init__.py", "config.py", "env.py", "plugin.py", "conftest.py",
                                                   "test_screw_touch.py"}
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation", "--target",
                    str(site), str(root)], check=True, timeout=300, cwd=tmp_path)
    env = {**os.environ, "PYTHONPATH": str(site)}
    listed = subprocess.run([sys.executable, "-m", "skillforge.cli", "list", "tasks"], capture_output=True, text=True,
                            env=env, timeout=120, check=True).stdout
    assert "screw_touch  touch a screw and hold  [screw_touch from skillforge-screw_touch 0.1.0]" in listed
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests"], cwd=root,
                          capture_output=True, text=True, env=env, timeout=600, check=False)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "3 passed" in proc.stdout


def test_a_name_that_is_no_identifier_or_a_folder_that_exists_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="lower-case Python identifier"):
        new_task("Drywall-Screw", tmp_path)
    new_task("drywall", tmp_path)
    with pytest.raises(ConfigError, match="exists already"):
        new_task("drywall", tmp_path)
