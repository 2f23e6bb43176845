"""Parsing of parameter values written by people: in scenario files and on the command line.

Numbers may be written as arithmetic on ``pi`` and ``e`` (``"pi/2"``, ``"1/3"``), so that the
scenario files can say what the paper says instead of 1.5707963267948966. Only numbers, the
two constants, ``+ - * / **`` and parentheses are accepted (no names, no calls).
"""

from __future__ import annotations

import ast
import math
import operator
import tomllib
from collections.abc import Callable
from typing import Any

from .errors import ScenarioError

_CONSTANTS = {"pi": math.pi, "e": math.e}
_BINOPS: dict[type[ast.operator], Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY: dict[type[ast.unaryop], Callable[[float], float]] = {ast.UAdd: operator.pos, ast.USub: operator.neg}


def _eval(node: ast.AST) -> float:
    if isinstance(node, ast.Expression):
        return _eval(node.body)
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id in _CONSTANTS:
        return _CONSTANTS[node.id]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        return _BINOPS[type(node.op)](_eval(node.left), _eval(node.right))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_eval(node.operand))
    raise ValueError("not an arithmetic expression")


def number(value: Any, what: str = "value") -> float:
    """A float from a number or an arithmetic string such as ``"pi/2"``."""
    if isinstance(value, bool):
        raise ScenarioError(f"{what}: expected a number, got a boolean")
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        try:
            return _eval(ast.parse(value.strip(), mode="eval"))
        except (SyntaxError, ValueError, ZeroDivisionError, OverflowError) as exc:
            raise ScenarioError(f"{what}: cannot read {value!r} as a number ({exc})") from None
    raise ScenarioError(f"{what}: expected a number, got {type(value).__name__}")


def parse_cli_value(text: str) -> Any:
    """A ``--set`` value: TOML syntax when it parses (``0.2``, ``[0.1, 0.2]``, ``true``, ``"x"``),
    a comma-separated list (``0.1,0.2``), otherwise the bare string (``ANFTSMC``, ``pi/2``)."""
    text = text.strip()
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        pass
    if "," in text:
        return [parse_cli_value(part) for part in text.split(",")]
    return text
