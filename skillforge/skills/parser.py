"""Skill expressions, parsed with Python's own ``ast``: ``a > b`` is a sequence, ``a | b`` a fallback.

    move_to(above=tile) > close_gripper > lift(0.2)
    retry(move_to(above=nearest) > close_gripper > lift, n=3) > place(at=bin)
    repeat_until(retreat, until=lift(0.1), max=3)

``|`` binds tighter than ``>`` (Python's precedence); use parentheses to group otherwise. Bare
words are strings (``above=tile``), and values like ``pretrained:grasp`` need no quotes. Every error
names the column in the expression. The same tree can come from a YAML file (see :func:`from_tree`).
"""

from __future__ import annotations

import ast
import dataclasses
import difflib
import re
from pathlib import Path
from typing import Any

import yaml
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from skillforge.errors import SkillError, UnknownComponentError
from skillforge.registry import Registry
from skillforge.skills.composite import Fallback, Leaf, Node, RepeatUntil, Retry, Sequence

COMBINATORS = ("sequence", "fallback", "retry", "repeat_until")
_BARE_VALUE = re.compile(r"=\s*([A-Za-z_./~][\w\-./:~]*)")  # quoted only if it holds ':' or '/' (a path, a URI)


def parse_skills(text: str, registry: Registry) -> Node:
    """A skill tree from an expression, or from a YAML file when ``text`` names one."""
    if text.strip().endswith((".yaml", ".yml")):
        return load_skill_file(Path(text.strip()), registry)
    source = _BARE_VALUE.sub(_quote_path, text.strip())
    try:
        tree = ast.parse(source, mode="eval").body
    except SyntaxError as exc:
        raise SkillError(f"skill expression {text!r}, column {exc.offset}: {exc.msg}") from exc
    return _Builder(text, registry).node(tree)


def _quote_path(match: re.Match) -> str:
    value = match.group(1)
    return f'="{value}"' if (":" in value or "/" in value) else match.group(0)


def load_skill_file(path: Path, registry: Registry) -> Node:
    if not path.is_file():
        raise SkillError(f"skill file {path} not found; pass skills=EXPRESSION or an existing YAML file")
    data = yaml.safe_load(path.read_text())
    data = data.get("skills", data) if isinstance(data, dict) and "skills" in data else data
    return parse_skills(data, registry) if isinstance(data, str) else from_tree(data, registry)


def from_tree(data: Any, registry: Registry, where: str = "skills") -> Node:
    """A tree from YAML: a name, ``{name: {params}}``, ``{sequence: [...]}``, ``{fallback: [...]}``,
    ``{retry: {do: NODE, n: 3}}`` or ``{repeat_until: {do: NODE, until: NODE, max: 5}}``."""
    if isinstance(data, str):
        return parse_skills(data, registry)
    if isinstance(data, list):
        return Sequence([from_tree(d, registry, f"{where}[{i}]") for i, d in enumerate(data)])
    if not isinstance(data, dict) or len(data) != 1:
        raise SkillError(f"{where}: expected a skill name or a one-key mapping, got {data!r}")
    (key, value), = data.items()
    if key in ("sequence", "fallback"):
        children = [from_tree(d, registry, f"{where}.{key}[{i}]") for i, d in enumerate(value or [])]
        return Sequence(children) if key == "sequence" else Fallback(children)
    if key == "retry":
        return Retry(from_tree(value["do"], registry, f"{where}.retry.do"), int(value.get("n", 3)))
    if key == "repeat_until":
        return RepeatUntil(from_tree(value["do"], registry, f"{where}.repeat_until.do"),
                           from_tree(value["until"], registry, f"{where}.repeat_until.until"), int(value.get("max", 5)))
    return Leaf(build_skill(registry, key, [], dict(value or {}), where))


def build_skill(registry: Registry, name: str, args: list[Any], kwargs: dict[str, Any], where: str):
    """Instantiate a registered skill; positional args map to the skill's declared positional fields."""
    try:
        spec = registry.get("skill", name)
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
    return spec.factory(config)


class _Builder:
    def __init__(self, text: str, registry: Registry) -> None:
        self.text = text
        self.registry = registry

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
            return Retry(self.node(args[0]), int(opts.get("n", 3)))
        if name == "repeat_until":
            until = next((k.value for k in keywords if k.arg == "until"), None)
            if len(args) != 1 or until is None:
                raise SkillError(f"{self.where(tree)}: repeat_until takes a skill and until=SKILL, "
                                 "e.g. repeat_until(retreat, until=lift(0.1), max=3)")
            opts = self.values([k for k in keywords if k.arg != "until"], tree)
            return RepeatUntil(self.node(args[0]), self.node(until), int(opts.get("max", 5)))
        values = [self.value(a) for a in args]
        return Leaf(build_skill(self.registry, name, values, self.values(keywords, tree), self.where(tree)),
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

