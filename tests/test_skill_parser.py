import pytest

from skillforge import SkillError
from skillforge.plugin_manager import load_plugins
from skillforge.skills import Fallback, Leaf, RepeatUntil, Retry, Sequence, parse_skills


@pytest.fixture(scope="module")
def plugins():
    return load_plugins()


def test_gt_is_a_sequence_and_positional_values_fill_declared_fields(plugins):
    tree = parse_skills("move_to(above=tile) > close_gripper > lift(0.2)", plugins)
    assert isinstance(tree, Sequence) and [c.name for c in tree.children] == ["move_to", "close_gripper", "lift"]
    assert tree.children[0].skill.config.above == "tile"  # a bare word is a string
    assert tree.children[2].skill.config.height == 0.2


def test_bar_is_a_fallback_and_binds_tighter_than_gt(plugins):
    tree = parse_skills("close_gripper | open_gripper > retreat", plugins)
    assert isinstance(tree, Sequence)
    assert isinstance(tree.children[0], Fallback) and len(tree.children[0].children) == 2


def test_retry_and_repeat_until_take_expressions(plugins):
    tree = parse_skills("retry(move_to(above=nearest) > close_gripper, n=4) > repeat_until(retreat, until=lift(0.1), max=2)",
                        plugins)
    retry, repeat = tree.children
    assert isinstance(retry, Retry) and retry.attempts == 4 and isinstance(retry.child, Sequence)
    assert isinstance(repeat, RepeatUntil) and repeat.max_rounds == 2 and isinstance(repeat.until, Leaf)


def test_values_with_colons_need_no_quotes(plugins):
    from skillforge.skills.parser import _BARE_VALUE, _quote_path

    assert _BARE_VALUE.sub(_quote_path, "policy(checkpoint=pretrained:grasp)") == 'policy(checkpoint="pretrained:grasp")'
    assert _BARE_VALUE.sub(_quote_path, "policy(checkpoint=/runs/g-ppo/2026-1) > lift(0.2)") == \
        'policy(checkpoint="/runs/g-ppo/2026-1") > lift(0.2)'
    assert _BARE_VALUE.sub(_quote_path, "move_to(above=tile, yaw=None)") == "move_to(above=tile, yaw=None)"


def test_unknown_skill_names_the_column_and_suggests(plugins):
    with pytest.raises(SkillError, match=r"column 30: unknown skill 'clse_gripper': did you mean 'close_gripper'"):
        parse_skills("move_to(pos=[0.5, 0, 0.3]) > clse_gripper", plugins)


def test_unknown_parameter_is_named_with_the_closest(plugins):
    with pytest.raises(SkillError, match=r"lift has no parameter 'hieght'; did you mean 'height'"):
        parse_skills("lift(hieght=0.2)", plugins)


def test_wrong_type_and_too_many_positionals(plugins):
    with pytest.raises(SkillError, match="lift"):
        parse_skills("lift(height=high)", plugins)
    with pytest.raises(SkillError, match="at most 1 positional"):
        parse_skills("lift(0.2, 0.3)", plugins)


def test_syntax_error_names_the_column(plugins):
    with pytest.raises(SkillError, match="column"):
        parse_skills("move_to(pos=[0.5, 0, 0.3] > lift", plugins)


def test_yaml_tree_and_yaml_expression(plugins, tmp_path):
    tree_file = tmp_path / "pick.yaml"
    tree_file.write_text("sequence:\n  - move_to: {above: nearest}\n  - retry: {n: 2, do: close_gripper}\n  - lift\n")
    tree = parse_skills(str(tree_file), plugins)
    assert isinstance(tree, Sequence) and isinstance(tree.children[1], Retry)
    expr_file = tmp_path / "expr.yaml"
    expr_file.write_text("skills: open_gripper > retreat(0.1)\n")
    assert parse_skills(str(expr_file), plugins).describe() == "open_gripper > retreat(height=0.1)"


def test_until_takes_a_task_quantity_truthy_or_compared(plugins):
    from skillforge.skills import Condition

    tree = parse_skills("repeat_until(retreat, until=in_bin, max=2)", plugins)
    assert tree.until == Condition("in_bin") and tree.describe() == "repeat_until(retreat, until=in_bin, max=2)"
    tree = parse_skills("repeat_until(retreat, until=distance<0.01)", plugins)
    assert tree.until == Condition("distance", "<", 0.01) and tree.until.holds({"distance": 0.005})
    assert isinstance(parse_skills("repeat_until(retreat, until=lift)", plugins).until, Leaf)  # a skill stays one


def test_counts_below_one_are_refused(plugins):
    with pytest.raises(SkillError, match="n=0 must be a whole number >= 1"):
        parse_skills("retry(open_gripper, n=0)", plugins)
    with pytest.raises(SkillError, match="max=0 must be"):
        parse_skills("repeat_until(open_gripper, until=lift, max=0)", plugins)
