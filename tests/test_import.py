"""`import skillforge` is cheap and has no side effects, yet the tasks are gymnasium ids."""

import json
import os
import subprocess
import sys


def python(code: str) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "LP_NUM_THREADS")}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120,
                          check=False)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_import_loads_no_plugin_no_gymnasium_and_sets_no_environment_variable():
    out = json.loads(python(
        "import os, sys, json; before = dict(os.environ); import skillforge; "
        "print(json.dumps({'loaded': sorted(m for m in sys.modules if m.startswith(('skillforge.tasks', "
        "'skillforge.plugins', 'skillforge.robots', 'mujoco', 'gymnasium', 'torch'))), "
        "'changed': sorted(k for k in os.environ if os.environ.get(k) != before.get(k))}))"))
    assert out == {"loaded": [], "changed": []}


def test_gymnasium_make_works_whichever_is_imported_first():
    for imports in ("import skillforge, gymnasium", "import gymnasium, skillforge"):
        out = python(f"{imports}; env = gymnasium.make('skillforge/Reach-v0', overrides=['task.max_steps=7']); "
                     "print(type(env.unwrapped).__name__, env.unwrapped.config.max_steps)")
        assert out.split() == ["ReachEnv", "7"], imports
