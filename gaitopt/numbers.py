"""A small whitelisted arithmetic parser for numbers written as text (``"pi/4"``, ``"-L/2"``).

Only numeric literals, the names ``pi`` and ``e`` and caller-supplied variables, unary
``+``/``-`` and the binary operators ``+ - * / **`` are accepted. Nothing is ``eval``-ed:
the expression is parsed with :mod:`ast` and walked.
"""

from __future__ import annotations

import ast
import math
import operator
from typing import Any, Mapping

from .errors import InputError

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv, ast.Pow: operator.pow}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}
CONSTANTS = {"pi": math.pi, "e": math.e}


def parse_number(text: Any, *, name: str = "value", variables: Mapping[str, float] | None = None) -> float:
    """Value of a number or of a whitelisted arithmetic expression such as ``"pi/4"``.

    Raises
    ------
    InputError
        The text is not a finite number or uses anything outside the whitelist; the
        message names ``name``.
    """
    if isinstance(text, bool):
        raise InputError(f"{name}: expected a number, got {text!r}")
    if isinstance(text, (int, float)):
        value = float(text)
    elif isinstance(text, str):
        names = dict(CONSTANTS)
        names.update(variables or {})
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError:
            raise InputError(f"{name}: {text!r} is not a number or arithmetic expression") from None
        value = _walk(tree.body, names, name, text)
    else:
        raise InputError(f"{name}: expected a number or an expression string, got {text!r}")
    if not math.isfinite(value):
        raise InputError(f"{name}: {text!r} is not finite")
    return value


def _walk(node: ast.AST, names: Mapping[str, float], name: str, text: str) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id in names:
            return float(names[node.id])
        raise InputError(f"{name}: unknown name {node.id!r} in {text!r}; accepted names: {', '.join(sorted(names))}")
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_walk(node.operand, names, name, text))
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        left, right = _walk(node.left, names, name, text), _walk(node.right, names, name, text)
        if isinstance(node.op, ast.Pow) and abs(right) > 64:
            raise InputError(f"{name}: exponent {right:g} in {text!r} is too large")
        try:
            return float(_BINARY[type(node.op)](left, right))
        except (ZeroDivisionError, OverflowError):
            raise InputError(f"{name}: {text!r} cannot be evaluated (division by zero or overflow)") from None
    raise InputError(f"{name}: {text!r} uses something other than numbers, names and + - * / **")
