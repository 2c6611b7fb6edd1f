"""Property-based: whatever a user types as overrides, config files, skill expressions or skill YAML, only the
project's own error comes out, as one line, and nothing is written. (hypothesis drives the inputs.)"""

import string
import tempfile

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.configuration import set_hypothesis_home_dir

from skillforge.config import _section_classes, compose, field_docs, load_config_file
from skillforge.errors import SkillforgeError
from skillforge.plugin_manager import load_plugins
from skillforge.plugins.learners.ppo.learner import PPOLearner
from skillforge.skills.parser import from_tree, parse_skills

set_hypothesis_home_dir(tempfile.mkdtemp(prefix="hypothesis-"))  # its caches go there, not into the checkout
PLUGINS = load_plugins()
BASE = ["task=reach", "learner=ppo"]
KEYS = sorted(field_docs(_section_classes(compose(PLUGINS.registry, BASE).specs)))
NASTY = ["", " ", "nan", "inf", "-inf", "1e999", "-1", "0", "1.5", "[", "]", "{", "{a: 1}", "[1, [2]]", "null", "~",
         "!!python/object/apply:os.system ['true']", "true", "'", '"', "\\", "\x00", "é", "1,2", "a=b", "${x}",
         "???", "None", "[]", "[a,b]", "99999999999999999999999"]
VALUES = st.one_of(st.sampled_from(NASTY), st.integers(-10**6, 10**6).map(str), st.floats(allow_nan=True).map(str),
                   st.text(alphabet=string.printable, max_size=12))
KEY = st.one_of(st.sampled_from(KEYS), st.sampled_from(["seed", "task", "learner", "reward", "preset", "config"]),
                st.text(alphabet=string.ascii_lowercase + "._", min_size=1, max_size=20))
FUZZ = settings(max_examples=150, deadline=None, database=None,  # writes nothing into the checkout
                suppress_health_check=[HealthCheck.function_scoped_fixture])


def _one_line(exc: BaseException) -> None:
    assert isinstance(exc, SkillforgeError), f"{type(exc).__name__}: {exc}"
    assert str(exc) and "\n" not in str(exc), repr(str(exc))


@FUZZ
@given(st.lists(st.tuples(KEY, VALUES), min_size=1, max_size=4))
def test_overrides_either_compose_and_build_the_learner_or_fail_in_one_line(tmp_path_factory, pairs):
    overrides = [*BASE, *(f"{k}={v}" for k, v in pairs), f"run.root={tmp_path_factory.mktemp('r')}"]
    try:
        cfg = compose(PLUGINS.registry, overrides)
        PPOLearner(cfg.learner)
    except Exception as exc:  # noqa: BLE001 - what is being tested
        _one_line(exc)


@FUZZ
@given(st.one_of(st.binary(max_size=200),
                 st.recursive(st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=8)),
                              lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                      st.dictionaries(st.sampled_from(["select", "task", "learner",
                                                                                        "seed", "max_steps", "x"]),
                                                                      inner, max_size=3)),
                              max_leaves=8).map(lambda d: yaml.safe_dump(d).encode())))
def test_config_files_either_load_or_fail_in_one_line(tmp_path_factory, content):
    path = tmp_path_factory.mktemp("c") / "config.yaml"
    path.write_bytes(content)
    try:
        data = load_config_file(str(path))
        compose(PLUGINS.registry, [f"config={path}"])
        assert isinstance(data, dict)
    except Exception as exc:  # noqa: BLE001
        _one_line(exc)


SKILL_TOKENS = ["lift", "retreat", "wait", "move_to", "place", "release", "open_gripper", "close_gripper", "retry",
                "repeat_until", "(", ")", ">", "|", ",", "=", "n", "max", "until", "0.1", "-5", "3", "0", "nan",
                "height", "above", "nearest", "bin", "in_bin", "<", "success", " ", "policy", "checkpoint", "x"]


@FUZZ
@given(st.lists(st.sampled_from(SKILL_TOKENS), min_size=1, max_size=12).map("".join))
def test_skill_expressions_either_parse_or_fail_in_one_line(text):
    try:
        parse_skills(text, PLUGINS)
    except Exception as exc:  # noqa: BLE001
        _one_line(exc)


@FUZZ
@given(st.recursive(st.one_of(st.none(), st.integers(-3, 5), st.sampled_from(["lift", "retreat", "wait", "abc", "0.1"])),
                    lambda inner: st.one_of(st.lists(inner, max_size=3),
                                            st.dictionaries(st.sampled_from(["do", "n", "max", "until", "skills",
                                                                             "sequence", "fallback", "retry", "args"]),
                                                            inner, max_size=3)),
                    max_leaves=10))
def test_skill_yaml_trees_either_build_or_fail_in_one_line(tree):
    try:
        from_tree(tree, PLUGINS)
    except Exception as exc:  # noqa: BLE001
        _one_line(exc)


@pytest.mark.parametrize("text", ["!!python/object/apply:os.system ['true']", "do: [", "do: lift\nn: abc"])
def test_known_bad_skill_yaml_is_refused(tmp_path, text):
    from skillforge.skills.parser import load_skill_file

    path = tmp_path / "skills.yaml"
    path.write_text(text)
    with pytest.raises(SkillforgeError):
        load_skill_file(path, PLUGINS)
