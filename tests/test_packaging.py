"""robots/, tasks/ and plugins/ install under the skillforge namespace, never as top-level names."""

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAPPING = {"skillforge": "skillforge", "robots": "skillforge.robots", "tasks": "skillforge.tasks",
           "plugins": "skillforge.plugins"}


def test_every_package_folder_is_listed_in_pyproject():
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    on_disk = set()
    for folder, namespace in MAPPING.items():
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder).parts
            on_disk.add(".".join((namespace, *rel)))
    assert on_disk == listed


def test_the_folders_are_importable_only_under_skillforge(tmp_path):
    """Run from another folder so the repo root is not on sys.path: only the installed mapping counts."""
    code = (
        "import importlib.util as u, json; "
        "print(json.dumps({n: u.find_spec(n) is not None for n in "
        "['skillforge.robots.iiwa14', 'skillforge.tasks.reach', 'skillforge.plugins.learners', "
        "'robots', 'tasks', 'plugins']}))"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True)
    found = __import__("json").loads(out.stdout)
    assert found == {"skillforge.robots.iiwa14": True, "skillforge.tasks.reach": True,
                     "skillforge.plugins.learners": True, "robots": False, "tasks": False, "plugins": False}
