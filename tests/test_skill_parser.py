import pytest

from skillforge import SkillError
from skillforge.plugin_manager import default_registry
from skillforge.skills import Fallback, Leaf, RepeatUntil, Retry, Sequence, parse_skills


@pytest.fixture(scope="module")
def registry():
    return default_registry()[1]


def test_gt_is_a_sequence_and_positional_values_fill_declared_fields(registry):
    tree = parse_skills("move_to(above=tile) > close_gripper > lift(0.2)", registry)
    assert isinstance(tree, Sequence) and [c.name for c in tree.children] == ["move_to", "close_gripper", "lift"]
    assert tree.children[0].skill.config.above == "tile"  # a bare word is a string
    assert tree.children[2].skill.config.height == 0.2


def test_bar_is_a_fallback_and_binds_tighter_than_gt(registry):
    tree = parse_skills("close_gripper | open_gripper > retreat", registry)
    assert isinstance(tree, Sequence)
    assert isinstance(tree.children[0], Fallback) and len(tree.children[0].children) == 2


def test_retry_and_repeat_until_take_expressions(registry):
    tree = parse_skills("retry(move_to(above=nearest) > close_gripper, n=4) > repeat_until(retreat, until=lift(0.1), max=2)",
                        registry)
    retry, repeat = tree.children
    assert isinstance(retry, Retry) and retry.attempts == 4 and isinstance(retry.child, Sequence)
    assert isinstance(repeat, RepeatUntil) and repeat.max_rounds == 2 and isinstance(repeat.until, Leaf)


def test_values_with_colons_need_no_quotes(registry):
    from skillforge.skills.parser import _BARE_VALUE, _quote_path

    assert _BARE_VALUE.sub(_quote_path, "policy(checkpoint=pretrained:grasp)") == 'policy(checkpoint="pretrained:grasp")'
    assert _BARE_VALUE.sub(_quote_path, "policy(checkpoint=/runs/g-ppo/2026-1) > lift(0.2)") == \
        'policy(checkpoint="/runs/g-ppo/2026-1") > lift(0.2)'
    assert _BARE_VALUE.sub(_quote_path, "move_to(above=tile, yaw=None)") == "move_to(above=tile, yaw=None)"


def test_unknown_skill_names_the_column_and_suggests(registry):
    with pytest.raises(SkillError, match=r"column 30: unknown skill 'clse_gripper': did you mean 'close_gripper'"):
        parse_skills("move_to(pos=[0.5, 0, 0.3]) > clse_gripper", registry)


def test_unknown_parameter_is_named_with_the_closest(registry):
    with pytest.raises(SkillError, match=r"lift has no parameter 'hieght'; did you mean 'height'"):
        parse_skills("lift(hieght=0.2)", registry)


def test_wrong_type_and_too_many_positionals(registry):
    with pytest.raises(SkillError, match="lift"):
        parse_skills("lift(height=high)", registry)
    with pytest.raises(SkillError, match="at most 1 positional"):
        parse_skills("lift(0.2, 0.3)", registry)


def test_syntax_error_names_the_column(registry):
    with pytest.raises(SkillError, match="column"):
        parse_skills("move_to(pos=[0.5, 0, 0.3] > lift", registry)


def test_yaml_tree_and_yaml_expression(registry, tmp_path):
    tree_file = tmp_path / "pick.yaml"
    tree_file.write_text("sequence:\n  - move_to: {above: nearest}\n  - retry: {n: 2, do: close_gripper}\n  - lift\n")
    tree = parse_skills(str(tree_file), registry)
    assert isinstance(tree, Sequence) and isinstance(tree.children[1], Retry)
    expr_file = tmp_path / "expr.yaml"
    expr_file.write_text("skills: open_gripper > retreat(0.1)\n")
    assert parse_skills(str(expr_file), registry).describe() == "open_gripper > retreat(height=0.1)"
