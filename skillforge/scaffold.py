"""``skillforge new task NAME``: an installable task plugin package with a passing test, to edit into your task.

The templates (``skillforge/templates/task``) are a complete small task, touch a point and hold it, that
implements every capability a learner or ``skillforge eval`` asks for, so each part of the contract has a
working example next to the place where it goes.
"""

from __future__ import annotations

import keyword
import string
from pathlib import Path

from skillforge.errors import ConfigError

TEMPLATES = Path(__file__).resolve().parent / "templates" / "task"


def task_files(name: str, description: str) -> dict[str, str]:
    """Relative path -> text of every file of the package for task ``name``."""
    if not name.isidentifier() or keyword.iskeyword(name) or name != name.lower():
        raise ConfigError(f"task name {name!r} must be a lower-case Python identifier (it is the package's name), "
                          "e.g. drywall_screw")
    values = {"name": name, "Name": "".join(part.title() for part in name.split("_")),
              "description": description or f"touch a point with the finger pads and hold it ({name})",
              "gym_id": f"skillforge/{''.join(part.title() for part in name.split('_'))}-v0",
              "touch_height": "0.015", "hold_time": "0.5"}
    files = {}
    for template in sorted(TEMPLATES.rglob("*.tmpl")):
        relative = template.relative_to(TEMPLATES).with_suffix("")  # drop .tmpl
        parts = [name if part == "package" else part for part in relative.parts]
        if parts[-1] == "test_task.py":
            parts[-1] = f"test_{name}.py"
        files[str(Path(*parts))] = string.Template(template.read_text()).substitute(values)
    return files


def new_task(name: str, directory: Path, description: str = "") -> Path:
    """Write the package into ``directory/skillforge-<name>``, which must not exist yet; returns it."""
    root = Path(directory) / f"skillforge-{name}"
    files = task_files(name, description)
    if root.exists():
        raise ConfigError(f"{root} exists already; choose another --dir or name (nothing is overwritten)")
    for relative, text in files.items():
        path = root / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root
