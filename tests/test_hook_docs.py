"""Every hook is documented in docs/plugins.md with its signature and docstring, and has a test."""

import inspect
import re
from pathlib import Path

from skillforge import hookspecs

ROOT = Path(__file__).resolve().parents[1]
HOOKS = {n: f for n, f in inspect.getmembers(hookspecs, inspect.isfunction) if n.startswith("skillforge_")}


def test_every_hook_is_on_the_plugins_page_with_its_signature_and_docstring():
    page = (ROOT / "docs" / "plugins.md").read_text()
    for name, fn in HOOKS.items():
        assert f"## `{name}`" in page, f"{name} missing from docs/plugins.md"
        assert f"{name}{inspect.signature(fn)}".replace("'", "") in page, f"{name}: signature out of date"
        assert inspect.cleandoc(fn.__doc__) in page, f"{name}: docstring out of date"


def test_every_hook_has_a_test_of_its_own():
    tests = "\n".join(p.read_text() for p in (ROOT / "tests").glob("test_*.py"))
    defined = set(re.findall(r"def (test_hook_\w+)", tests))
    for name in HOOKS:
        short = name.removeprefix("skillforge_")
        assert any(t == f"test_hook_{short}" or t.startswith(f"test_hook_{short}_") for t in defined), \
            f"no test named test_hook_{short}"


def test_every_run_time_hook_has_a_typed_call_with_the_same_parameters():
    from skillforge.hooks import Hooks

    for name, fn in HOOKS.items():
        if name.startswith("skillforge_register_"):
            continue  # called per plugin by the plugin manager, to attribute a failure
        method = getattr(Hooks, name.removeprefix("skillforge_"))
        assert list(inspect.signature(method).parameters)[1:] == list(inspect.signature(fn).parameters), name
