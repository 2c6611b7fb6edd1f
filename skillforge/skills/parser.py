"""Skill expressions, parsed with Python's own ``ast``: ``a > b`` is a sequence, ``a | b`` a fallback.

    move_to(above=tile) > close_gripper > lift(0.2)
    retry(move_to(above=nearest) > close_gripper > lift, n=3) > place(at=bin)
    repeat_until(retreat, until=lift(0.1), max=3)
    repeat_until(nudge, until=in_bin, max=3)           # until= a task quantity: truthy...
    repeat_until(nudge, until=distance<0.01, max=3)    # ...or compared with a number

``|`` binds tighter than ``>`` (Python's precedence); use parentheses to group otherwise. Bare
words are strings (``above=tile``), and values like ``pretrained:grasp`` need no quotes. Every error
names the column in the expression. The same tree can come from a YAML file (see :func:`from_tree`).
"""

from __future__ import annotations

import ast
import dataclasses
import difflib
import re
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from skillforge.errors import SkillError, UnknownComponentError
from skillforge.fields import check_ranges
from skillforge.skills.composite import CONDITION_OPS, Condition, Fallback, Leaf, Node, RepeatUntil, Retry, Sequence

if TYPE_CHECKING:
    from skillforge.plugin_manager import Plugins

COMBINATORS = ("sequence", "fallback", "retry", "repeat_until")
_BARE_VALUE = re.compile(r"=\s*([A-Za-z_./~][\w\-./:~]*)")  # quoted only if it holds ':' or '/' (a path, a URI)


def _parse(source: str) -> ast.expr:
    """Python's parser, without its SyntaxWarnings ("invalid decimal literal" for ``0.1lift``): a bad expression
    gets our one-line error, not a warning on stderr besides."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SyntaxWarning)
        return ast.parse(source, mode="eval").body


def parse_skills(text: str, plugins: Plugins) -> Node:
    """A skill tree from an expression, or from a YAML file when ``text`` names one."""
    if text.strip().endswith((".yaml", ".yml")):
        return load_skill_file(Path(text.strip()), plugins)
    source = _BARE_VALUE.sub(_quote_path, text.strip())
    try:
        tree = _parse(source)
    except SyntaxError as exc:
        raise SkillError(f"skill expression {text!r}, column {exc.offset}: {exc.msg}") from exc
    return _Builder(text, plugins).node(tree)


def _quote_path(match: re.Match) -> str:
    value = match.group(1)
    return f'="{value}"' if (":" in value or "/" in value) else match.group(0)


def load_skill_file(path: Path, plugins: Plugins) -> Node:
    if not path.is_file():
        raise SkillError(f"skill file {path} not found; pass skills=EXPRESSION or an existing YAML file")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        first = str(exc).strip().splitlines()
        raise SkillError(f"skill file {path} is not valid YAML text: {first[0] if first else type(exc).__name__}") from exc
    data = data.get("skills", data) if isinstance(data, dict) and "skills" in data else data
    return parse_skills(data, plugins) if isinstance(data, str) else from_tree(data, plugins)


def from_tree(data: Any, plugins: Plugins, where: str = "skills") -> Node:
    """A tree from YAML: a name, ``{name: {params}}``, ``{sequence: [...]}``, ``{fallback: [...]}``,
    ``{retry: {do: NODE, n: 3}}`` or ``{repeat_until: {do: NODE, until: NODE, max: 5}}``."""
    if isinstance(data, str):
        return parse_skills(data, plugins)
    if isinstance(data, list):
        return Sequence([from_tree(d, plugins, f"{where}[{i}]") for i, d in enumerate(data)])
    if not isinstance(data, dict) or len(data) != 1:
        raise SkillError(f"{where}: expected a skill name or a one-key mapping, got {data!r}")
    (key, value), = data.items()
    if not isinstance(key, str):
        raise SkillError(f"{where}: {key!r} is no skill name; a mapping's key names a skill or sequence, fallback, "
                         "retry, repeat_until")
    if key in ("sequence", "fallback"):
        if value is not None and not isinstance(value, list):
            raise SkillError(f"{where}.{key}: expected a list of skills, got {value!r}")
        children = [from_tree(d, plugins, f"{where}.{key}[{i}]") for i, d in enumerate(value or [])]
        return Sequence(children) if key == "sequence" else Fallback(children)
    if key in ("retry", "repeat_until"):
        needed = ("do",) if key == "retry" else ("do", "until")
        if not isinstance(value, dict) or any(k not in value for k in needed):
            example = "{retry: {do: lift, n: 3}}" if key == "retry" else "{repeat_until: {do: retreat, until: in_bin}}"
            raise SkillError(f"{where}.{key}: needs {' and '.join(needed)}, e.g. {example}; got {value!r}")
    if key == "retry":
        return Retry(from_tree(value["do"], plugins, f"{where}.retry.do"), _count(value.get("n", 3), "n", where))
    if key == "repeat_until":
        until = value["until"]
        condition = _condition_text(until, plugins) if isinstance(until, str) else None
        return RepeatUntil(from_tree(value["do"], plugins, f"{where}.repeat_until.do"),
                           condition or from_tree(until, plugins, f"{where}.repeat_until.until"),
                           _count(value.get("max", 5), "max", where))
    if value is not None and not isinstance(value, dict):
        raise SkillError(f"{where}.{key}: expected its parameters as a mapping (e.g. {{{key}: {{max_steps: 20}}}}), "
                         f"got {value!r}")
    return Leaf(build_skill(plugins, key, [], dict(value or {}), where))


def _count(value: Any, key: str, where: str) -> int:
    """``n=`` of retry and ``max=`` of repeat_until: a whole number of at least 1."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise SkillError(f"{where}: {key}={value!r} must be a whole number >= 1")
    return value


def _condition_text(text: str, plugins: Plugins) -> Condition | None:
    """``in_bin`` or ``distance<0.01`` as a :class:`Condition`; None when it names a skill (or is not one)."""
    try:
        tree = _parse(text.strip())
    except SyntaxError:
        return None
    return _condition(tree, plugins)


def _condition(tree: ast.expr, plugins: Plugins) -> Condition | None:
    """A bare word that is no skill is a task quantity; ``word <op> number`` compares one."""
    if isinstance(tree, ast.Name) and tree.id not in plugins.registry.names("skill") and tree.id not in COMBINATORS:
        return Condition(tree.id)
    if (isinstance(tree, ast.Compare) and len(tree.ops) == 1 and isinstance(tree.left, ast.Name)
            and isinstance(tree.comparators[0], ast.Constant) and isinstance(tree.comparators[0].value, (int, float))):
        op = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "=="}.get(type(tree.ops[0]))
        if op in CONDITION_OPS:
            return Condition(tree.left.id, op, float(tree.comparators[0].value))
    return None


def build_skill(plugins: Plugins, name: str, args: list[Any], kwargs: dict[str, Any], where: str):
    """Instantiate a registered skill; positional args map to the skill's declared positional fields."""
    try:
        spec = plugins.registry.get("skill", name)
    except UnknownComponentError as exc:
        raise SkillError(f"{where}: {exc}") from exc
    positional = spec.defaults.get("positional", ())
    if len(args) > len(positional):
        raise SkillError(f"{where}: {name} takes at most {len(positional)} positional value(s) "
                         f"({', '.join(positional) or 'none'}), got {len(args)}")
    params = dict(zip(positional, args)) | kwargs
    fields = {f.name for f in dataclasses.fields(spec.config_cls)}
    for key in params:
        if key not in fields:
            close = difflib.get_close_matches(key, fields, n=1)
            hint = f"did you mean '{close[0]}'? " if close else ""
            raise SkillError(f"{where}: {name} has no parameter '{key}'; {hint}parameters: {', '.join(sorted(fields))}")
    try:
        config = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(spec.config_cls), params))
    except OmegaConfBaseException as exc:
        raise SkillError(f"{where}: {name}: {str(exc).splitlines()[0]}") from exc
    problems = check_ranges(config, name)
    if problems:
        raise SkillError(f"{where}: {'; '.join(problems)}")
    skill = spec.factory(config)
    skill.prepare(plugins)
    return skill


class _Builder:
    def __init__(self, text: str, plugins: Plugins) -> None:
        self.text = text
        self.plugins = plugins

    def where(self, node: ast.AST) -> str:
        return f"skill expression {self.text!r}, column {getattr(node, 'col_offset', 0) + 1}"

    def node(self, tree: ast.expr) -> Node:
        if isinstance(tree, ast.Compare) and all(isinstance(op, ast.Gt) for op in tree.ops):
            return Sequence(self._flatten([tree.left, *tree.comparators], Sequence))
        if isinstance(tree, ast.BinOp) and isinstance(tree.op, ast.BitOr):
            return Fallback(self._flatten([tree.left, tree.right], Fallback))
        if isinstance(tree, ast.Name):
            return self.call(tree.id, [], [], tree)
        if isinstance(tree, ast.Call) and isinstance(tree.func, ast.Name):
            return self.call(tree.func.id, tree.args, tree.keywords, tree)
        raise SkillError(f"{self.where(tree)}: expected a skill, '>' (then), '|' (else) or a combinator "
                         f"({', '.join(COMBINATORS)})")

    def _flatten(self, parts: list[ast.expr], kind: type) -> list[Node]:
        children: list[Node] = []
        for part in parts:
            child = self.node(part)
            children.extend(child.children if isinstance(child, kind) else [child])  # (a > b) > c == a > b > c
        return children

    def call(self, name: str, args: list[ast.expr], keywords: list[ast.keyword], tree: ast.AST) -> Node:
        if name in ("sequence", "fallback"):
            children = [self.node(a) for a in args]
            return Sequence(children) if name == "sequence" else Fallback(children)
        if name == "retry":
            opts = self.values(keywords, tree)
            if len(args) != 1:
                raise SkillError(f"{self.where(tree)}: retry takes one skill expression, e.g. retry(grasp > lift, n=3)")
            return Retry(self.node(args[0]), _count(opts.get("n", 3), "n", self.where(tree)))
        if name == "repeat_until":
            until = next((k.value for k in keywords if k.arg == "until"), None)
            if len(args) != 1 or until is None:
                raise SkillError(f"{self.where(tree)}: repeat_until takes a skill and until=SKILL or until=QUANTITY, "
                                 "e.g. repeat_until(retreat, until=lift(0.1), max=3)")
            opts = self.values([k for k in keywords if k.arg != "until"], tree)
            return RepeatUntil(self.node(args[0]), _condition(until, self.plugins) or self.node(until),
                               _count(opts.get("max", 5), "max", self.where(tree)))
        values = [self.value(a) for a in args]
        return Leaf(build_skill(self.plugins, name, values, self.values(keywords, tree), self.where(tree)),
                    position=getattr(tree, "col_offset", 0))

    def values(self, keywords: list[ast.keyword], tree: ast.AST) -> dict[str, Any]:
        if any(k.arg is None for k in keywords):
            raise SkillError(f"{self.where(tree)}: **kwargs are not allowed in a skill expression")
        return {k.arg: self.value(k.value) for k in keywords}

    def value(self, node: ast.expr) -> Any:
        if isinstance(node, ast.Name):
            return node.id  # bare words are strings: above=tile
        try:
            return ast.literal_eval(node)
        except ValueError as exc:
            raise SkillError(f"{self.where(node)}: a parameter must be a number, a word, a string or a list") from exc

