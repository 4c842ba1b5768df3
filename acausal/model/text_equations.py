"""Equations and expressions written as text in YAML, parsed without evaluating Python.

A generic ``equations`` component lets a model state its equations as text::

    equations:
      - der(x) = vx
      - x**2 + y**2 = L**2

The text is parsed by :func:`ast.parse` into a syntax tree which is then walked
here, node by node, building sympy expressions. Nothing is ever evaluated as
Python, and sympy's own string parsers (``sympify``, ``parse_expr``) are not used
because they call ``eval``. Every node type, name and function must be on an
explicit whitelist; anything else is refused with
:class:`~acausal.errors.ForbiddenNameError` (a name that is not allowed) or
:class:`~acausal.errors.EquationSyntaxError` (a construct that is not allowed, or
text that does not parse).

The language
------------
- numbers: ``2``, ``0.5``, ``1e-6``;
- ``+``, ``-`` (also unary), ``*``, ``/``, ``**`` and parentheses;
- the names given by the caller, including dotted ones such as ``flange.s``;
- ``time``, and the constants ``pi`` and ``e`` (names given by the caller win);
- the functions in :data:`FUNCTIONS`, e.g. ``der(x)``, ``sqrt(x)``,
  ``atan2(y, x)``, ``max(a, b, c)`` and ``ifelse(condition, a, b)``, whose
  condition may use ``<``, ``<=``, ``>``, ``>=`` (chained too) and ``and``/``or``.
"""

from __future__ import annotations

import ast
import difflib
import math
import re
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import sympy

from acausal.errors import EquationSyntaxError, ForbiddenNameError, Location
from acausal.model.smooth import signed_sqrt, smooth_sign
from acausal.model.symbols import der, time

__all__ = ["CONSTANTS", "FUNCTIONS", "parse_equation", "parse_expression"]


@dataclass(frozen=True)
class _Function:
    build: Callable[..., sympy.Basic]
    fewest: int
    most: int | None  # None: no upper limit

    def arity_text(self) -> str:
        if self.most is None:
            return f"{self.fewest} or more arguments"
        plural = "s" if self.fewest != 1 else ""
        return f"exactly {self.fewest} argument{plural}"


def _ifelse(condition: sympy.Basic, when_true: sympy.Expr, when_false: sympy.Expr) -> sympy.Expr:
    return sympy.Piecewise((when_true, condition), (when_false, True))


def _interp(x: sympy.Expr, abscissae: list, ordinates: list) -> sympy.Expr:
    """Piecewise-linear table lookup, holding the end values outside the table (C⁰)."""
    pieces = [(ordinates[0], x < abscissae[0])]
    for i in range(len(abscissae) - 1):
        slope = (ordinates[i + 1] - ordinates[i]) / (abscissae[i + 1] - abscissae[i])
        pieces.append((ordinates[i] + slope * (x - abscissae[i]), x < abscissae[i + 1]))
    pieces.append((ordinates[-1], True))
    return sympy.Piecewise(*pieces)


#: The functions text may call, by name, with their argument counts.
FUNCTIONS: dict[str, _Function] = {
    "der": _Function(der, 1, 1),
    "sqrt": _Function(sympy.sqrt, 1, 1),
    "exp": _Function(sympy.exp, 1, 1),
    "log": _Function(sympy.log, 1, 1),
    "sin": _Function(sympy.sin, 1, 1),
    "cos": _Function(sympy.cos, 1, 1),
    "tan": _Function(sympy.tan, 1, 1),
    "asin": _Function(sympy.asin, 1, 1),
    "acos": _Function(sympy.acos, 1, 1),
    "atan": _Function(sympy.atan, 1, 1),
    "atan2": _Function(sympy.atan2, 2, 2),
    "sinh": _Function(sympy.sinh, 1, 1),
    "cosh": _Function(sympy.cosh, 1, 1),
    "tanh": _Function(sympy.tanh, 1, 1),
    "abs": _Function(sympy.Abs, 1, 1),
    "sign": _Function(sympy.sign, 1, 1),
    "min": _Function(sympy.Min, 2, None),
    "max": _Function(sympy.Max, 2, None),
    "ifelse": _Function(_ifelse, 3, 3),
    "interp": _Function(_interp, 3, 3),
    "signed_sqrt": _Function(signed_sqrt, 2, 2),
    "smooth_sign": _Function(smooth_sign, 2, 2),
}

#: Names every text may use besides the caller's (which take precedence).
CONSTANTS: dict[str, sympy.Expr] = {"time": time, "pi": sympy.pi, "e": sympy.E}

_COMPARISONS = {ast.Lt: sympy.Lt, ast.LtE: sympy.Le, ast.Gt: sympy.Gt, ast.GtE: sympy.Ge}

_OPERATOR_SYMBOLS = {
    ast.FloorDiv: "//",
    ast.Mod: "%",
    ast.MatMult: "@",
    ast.LShift: "<<",
    ast.RShift: ">>",
    ast.BitOr: "|",
    ast.BitAnd: "&",
    ast.BitXor: "^",
    ast.Invert: "~",
    ast.Not: "not",
    ast.Eq: "==",
    ast.NotEq: "!=",
    ast.Is: "is",
    ast.IsNot: "is not",
    ast.In: "in",
    ast.NotIn: "not in",
}

# Operators of equal precedence, whose left-leaning chains are walked in a loop.
_OPERATOR_GROUPS = {ast.Add: "sum", ast.Sub: "sum", ast.Mult: "product", ast.Div: "product"}

# Node types refused as constructs, in words the user knows.
_CONSTRUCT_WORDS = {
    ast.Subscript: "indexing with [...]",
    ast.Slice: "a slice",
    ast.List: "a list [...]",
    ast.Tuple: "a tuple (a comma outside a function call)",
    ast.Dict: "a dictionary {...}",
    ast.Set: "a set {...}",
    ast.ListComp: "a comprehension",
    ast.SetComp: "a comprehension",
    ast.DictComp: "a comprehension",
    ast.GeneratorExp: "a generator expression",
    ast.Lambda: "a lambda",
    ast.IfExp: "an 'a if condition else b' expression",
    ast.Starred: "a starred argument (*)",
    ast.JoinedStr: "an f-string",
    ast.FormattedValue: "an f-string",
    ast.NamedExpr: "an assignment expression (:=)",
    ast.Await: "'await'",
    ast.Yield: "'yield'",
    ast.YieldFrom: "'yield from'",
    ast.Compare: "a comparison",
    ast.BoolOp: "'and'/'or'",
}

# A lone '=': not part of '==', '<=', '>=', '!=' or ':='.
_LONE_EQUALS = re.compile(r"(?<![=<>!:])=(?!=)")

# Longer texts are shown in messages as a window around the error.
_MAX_SHOWN = 80

# Refuse integer powers whose result would need more bits than this: "9**9**9"
# in a YAML file must not hang the compiler.
_MAX_POWER_BITS = 100_000


class _Parser:
    """Walks one parsed side of a text, turning whitelisted nodes into sympy."""

    def __init__(
        self,
        text: str,
        part_start: int,
        names: Mapping[str, sympy.Expr],
        where: Location,
        kind: str,
    ):
        self.text = text
        self.part_start = part_start
        self.names = names
        self.where = where
        self.kind = kind
        self.flat_part = ""

    # -- errors -------------------------------------------------------------

    def position_text(self, offset: int | None) -> str:
        """Where a character offset is, and the text (shortened around it if long)."""
        text = self.text
        shown = text
        if len(text) > _MAX_SHOWN:
            # A window around the offending spot rather than the whole text.
            centre = offset if offset is not None else 0
            start = max(0, min(centre - _MAX_SHOWN // 2, len(text) - _MAX_SHOWN))
            shown = text[start : start + _MAX_SHOWN]
            shown = ("..." if start > 0 else "") + shown
            shown += "..." if start + _MAX_SHOWN < len(text) else ""
        # Errors render on one line: no newlines or control characters in the excerpt.
        shown = "".join(" " if ch in "\r\n\t" else "?" if ord(ch) < 32 else ch for ch in shown)
        shown = f"the {self.kind} '{shown}'"
        if offset is None:
            return f"in {shown}"
        before = text[:offset]
        line = before.count("\n") + 1
        column = offset - (before.rfind("\n") + 1) + 1
        if "\n" in text:
            return f"at line {line}, column {column} of {shown}"
        return f"at column {column} of {shown}"

    def node_offset(self, node: ast.AST | None) -> int | None:
        """The character offset in the whole text of a node (ast counts UTF-8 bytes)."""
        byte_offset = getattr(node, "col_offset", None)
        if byte_offset is None:
            return None
        characters = len(self.flat_part.encode("utf-8")[:byte_offset].decode("utf-8", "ignore"))
        return self.part_start + characters

    def fail(
        self,
        error_class: type[EquationSyntaxError] | type[ForbiddenNameError],
        problem: str,
        node: ast.AST | None = None,
        hint: str | None = None,
        offset: int | None = None,
        **details: object,
    ) -> Exception:
        if offset is None:
            offset = self.node_offset(node)
        message = f"{problem} ({self.position_text(offset)})"
        facts: dict[str, object] = {"text": self.text}
        if offset is not None:
            facts["column"] = offset + 1
        facts.update(details)
        return error_class(message, location=self.where, hint=hint, details=facts)

    def unknown_name(self, name: str, node: ast.AST, problem: str) -> Exception:
        candidates = sorted({*self.names, *CONSTANTS})
        return self.fail(
            ForbiddenNameError, problem, node, hint=_suggestion(name, candidates), name=name
        )

    # -- parsing ------------------------------------------------------------

    def parse(self, part: str, label: str = "text") -> sympy.Expr:
        """Parse ``part`` (which starts at ``self.part_start`` in the text).

        ``label`` names the part ("the left side") if it turns out empty.
        """
        stripped = part.lstrip()
        self.part_start += len(part) - len(stripped)
        # Newlines become spaces (same length, so offsets hold) so that YAML block
        # scalars spanning several lines parse as one expression.
        self.flat_part = stripped.replace("\r", " ").replace("\n", " ")
        if not self.flat_part.strip():
            raise self.fail(EquationSyntaxError, f"{label} is empty", offset=self.part_start)
        if "#" in self.flat_part:
            # Once lines are joined, a comment would silently swallow the rest of
            # a multi-line equation; YAML comments belong outside the text.
            raise self.fail(
                EquationSyntaxError,
                "'#' is not allowed in an equation",
                offset=self.part_start + self.flat_part.index("#"),
                hint="put comments on their own YAML line, outside the quotes",
            )
        try:
            with warnings.catch_warnings():
                # Python warns about text such as "1and"; the user gets our errors instead.
                warnings.simplefilter("ignore", SyntaxWarning)
                warnings.simplefilter("ignore", DeprecationWarning)
                tree = ast.parse(self.flat_part, mode="eval")
        except SyntaxError as error:
            offset = None
            if error.offset is not None:
                offset = self.part_start + max(error.offset - 1, 0)
            raise self.fail(
                EquationSyntaxError,
                f"syntax error: {error.msg}",
                offset=offset,
                hint="write it like the expression of a formula: x**2 + 2*y - der(v)",
            ) from None
        except ValueError as error:  # e.g. a null character in the text
            raise self.fail(
                EquationSyntaxError, f"syntax error: {error}", offset=self.part_start
            ) from None
        except (RecursionError, MemoryError):
            raise self.too_deep() from None
        try:
            return self.expression(tree.body)
        except RecursionError:
            raise self.too_deep() from None

    def too_deep(self) -> Exception:
        return self.fail(
            EquationSyntaxError,
            "the text is nested too deeply to parse",
            offset=self.part_start,
            hint="split it into smaller expressions",
        )

    def expression(self, node: ast.AST) -> sympy.Expr:
        if isinstance(node, ast.Constant):
            return self.constant(node)
        if isinstance(node, (ast.Name, ast.Attribute)):
            return self.name(node)
        if isinstance(node, ast.UnaryOp):
            return self.unary(node)
        if isinstance(node, ast.BinOp):
            return self.binary(node)
        if isinstance(node, ast.Call):
            return self.call(node)
        if isinstance(node, (ast.Compare, ast.BoolOp)):
            raise self.fail(
                EquationSyntaxError,
                f"{_CONSTRUCT_WORDS[type(node)]} can only be the condition of ifelse(...)",
                node,
                hint="write ifelse(x < 0, value_if_true, value_if_false)",
            )
        if isinstance(node, ast.IfExp):
            raise self.fail(
                EquationSyntaxError,
                f"{_CONSTRUCT_WORDS[ast.IfExp]} is not allowed",
                node,
                hint="write ifelse(condition, a, b)",
            )
        raise self.construct(node)

    def construct(self, node: ast.AST) -> Exception:
        words = _CONSTRUCT_WORDS.get(type(node), f"the construct '{type(node).__name__}'")
        return self.fail(
            EquationSyntaxError,
            f"{words} is not allowed",
            node,
            hint="only numbers, names, + - * / **, parentheses and the whitelisted "
            "functions are allowed",
            construct=type(node).__name__,
        )

    def constant(self, node: ast.Constant) -> sympy.Expr:
        value = node.value
        if isinstance(value, bool) or value is None:
            raise self.fail(
                EquationSyntaxError,
                f"'{value}' is not a number",
                node,
                hint="conditions belong in ifelse(x < 0, a, b)",
            )
        if isinstance(value, int):
            return sympy.Integer(value)
        if isinstance(value, float):
            if not math.isfinite(value):
                raise self.fail(EquationSyntaxError, "the number is too large", node)
            return sympy.Float(value)
        if value is Ellipsis:
            raise self.fail(EquationSyntaxError, "'...' is not allowed", node)
        if isinstance(value, complex):
            raise self.fail(EquationSyntaxError, "imaginary numbers are not allowed", node)
        if isinstance(value, (str, bytes)):
            raise self.fail(
                EquationSyntaxError,
                "text in quotes is not allowed",
                node,
                hint="write names without quotes",
                construct="string",
            )
        raise self.construct(node)

    def dotted_name(self, node: ast.Name | ast.Attribute) -> str:
        """``flange.s`` from the attribute chain, refusing dunders and non-name bases."""
        parts = []
        current: ast.AST = node
        while isinstance(current, ast.Attribute):
            parts.append(current.attr)
            current = current.value
        if isinstance(current, ast.Name):
            parts.append(current.id)
        name = ".".join(reversed(parts))
        # Dunders first: "x.__class__" and "f(x).__class__" are both attacks, and
        # should read as such whatever stands before the dot.
        for part in parts:
            if part.startswith("__"):
                raise self.fail(
                    ForbiddenNameError,
                    f"the name '{name}' is forbidden (names starting with '__' are never allowed)",
                    node,
                    name=name,
                )
        if not isinstance(current, ast.Name):
            # Report problems in reading order: in "__import__('os').system" the
            # forbidden call comes before the attribute access.
            self.expression(current)
            raise self.fail(
                EquationSyntaxError,
                f"'.{parts[-1]}' can only follow a name, as in flange.s",
                node,
                construct="attribute access",
            )
        return name

    def name(self, node: ast.Name | ast.Attribute) -> sympy.Expr:
        name = self.dotted_name(node)
        if name in self.names:
            return self.names[name]
        if name in CONSTANTS:
            return CONSTANTS[name]
        if name in FUNCTIONS:
            raise self.fail(
                ForbiddenNameError,
                f"'{name}' is a function: call it, as in {name}(x)",
                node,
                name=name,
            )
        raise self.unknown_name(name, node, f"unknown name '{name}'")

    def unary(self, node: ast.UnaryOp) -> sympy.Expr:
        if isinstance(node.op, ast.UAdd):
            return self.expression(node.operand)
        if isinstance(node.op, ast.USub):
            return -self.expression(node.operand)
        symbol = _OPERATOR_SYMBOLS.get(type(node.op), type(node.op).__name__)
        hint = "write the opposite comparison instead" if symbol == "not" else None
        raise self.fail(EquationSyntaxError, f"the operator '{symbol}' is not allowed", node, hint)

    def binary(self, node: ast.BinOp) -> sympy.Expr:
        # Long sums and products parse as left-leaning chains of + and - (or * and
        # /); walk down such a chain in a loop rather than by recursion, so that a
        # long polynomial does not hit Python's recursion limit. Terms are still
        # combined one by one, as Python would, to keep sympy's exact semantics.
        self.check_operator(node)
        group = _OPERATOR_GROUPS.get(type(node.op))
        chain = [node]
        current: ast.AST = node.left
        while (
            group is not None
            and isinstance(current, ast.BinOp)
            and _OPERATOR_GROUPS.get(type(current.op)) == group
        ):
            chain.append(current)
            current = current.left
        value = self.expression(current)
        for link in reversed(chain):
            value = self.combine(link, value, self.expression(link.right))
        return value

    def check_operator(self, node: ast.BinOp) -> None:
        operator = node.op
        if not isinstance(operator, (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)):
            symbol = _OPERATOR_SYMBOLS.get(type(operator), type(operator).__name__)
            hint = "write x**2 for a power" if isinstance(operator, ast.BitXor) else None
            raise self.fail(
                EquationSyntaxError, f"the operator '{symbol}' is not allowed", node, hint
            )

    def combine(self, node: ast.BinOp, left: sympy.Expr, right: sympy.Expr) -> sympy.Expr:
        operator = node.op
        if isinstance(operator, ast.Add):
            return left + right
        if isinstance(operator, ast.Sub):
            return left - right
        if isinstance(operator, ast.Mult):
            return left * right
        if isinstance(operator, ast.Div):
            return self.checked(lambda: left / right, node.right, "division")
        self.check_power_size(left, right, node)
        return self.checked(lambda: left**right, node, "power")

    def check_power_size(self, base: sympy.Expr, exponent: sympy.Expr, node: ast.AST) -> None:
        if not (getattr(base, "is_Rational", False) and getattr(exponent, "is_Number", False)):
            return
        if base in (0, 1, -1):
            return
        bits = max(abs(base.p).bit_length(), abs(base.q).bit_length())
        if abs(float(exponent)) * bits > _MAX_POWER_BITS:
            raise self.fail(
                EquationSyntaxError,
                "the power is too large to compute",
                node,
                hint="use a smaller exponent",
            )

    def checked(self, build: Callable[[], sympy.Expr], node: ast.AST, what: str) -> sympy.Expr:
        """Build with sympy, turning its failures and undefined results into errors."""
        try:
            result = build()
        except (TypeError, ValueError, ArithmeticError) as error:
            problem = f"cannot build the {what}: {error}"
            raise self.fail(EquationSyntaxError, problem, node) from None
        if result.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
            raise self.fail(
                EquationSyntaxError,
                f"the {what} gives an infinite or undefined value",
                node,
                hint="look for a division by zero",
            )
        if result.has(sympy.I):
            raise self.fail(EquationSyntaxError, f"the {what} gives an imaginary value", node)
        return result

    def call(self, node: ast.Call) -> sympy.Expr:
        if not isinstance(node.func, ast.Name):
            if isinstance(node.func, ast.Attribute):
                name = self.dotted_name(node.func)
                raise self.fail(
                    ForbiddenNameError,
                    f"'{name}' is not a function that may be called",
                    node,
                    hint=_suggestion(name.rsplit(".", 1)[-1], sorted(FUNCTIONS)),
                    name=name,
                )
            self.expression(node.func)
            raise self.fail(
                EquationSyntaxError,
                "only named functions may be called, as in sin(x)",
                node,
                construct="call",
            )
        name = node.func.id
        if name.startswith("__"):
            raise self.fail(
                ForbiddenNameError,
                f"the name '{name}' is forbidden (names starting with '__' are never allowed)",
                node,
                name=name,
            )
        function = FUNCTIONS.get(name)
        if function is None:
            if name in self.names or name in CONSTANTS:
                problem = f"'{name}' is a variable, not a function"
            else:
                problem = f"unknown function '{name}'"
            raise self.fail(
                ForbiddenNameError,
                problem,
                node,
                hint=_suggestion(name, sorted(FUNCTIONS)),
                name=name,
            )
        if node.keywords:
            raise self.fail(
                EquationSyntaxError,
                f"keyword arguments are not allowed in {name}(...)",
                node.keywords[0].value,
                hint="pass the arguments by position",
                construct="keyword argument",
            )
        for argument in node.args:
            if isinstance(argument, ast.Starred):
                raise self.construct(argument)
        count = len(node.args)
        if count < function.fewest or (function.most is not None and count > function.most):
            raise self.fail(
                EquationSyntaxError,
                f"{name}() takes {function.arity_text()}, not {count}",
                node,
            )
        if name == "ifelse":
            arguments = [self.condition(node.args[0])] + [
                self.expression(argument) for argument in node.args[1:]
            ]
        elif name == "interp":
            arguments = [self.expression(node.args[0]), *self.table(node.args[1], node.args[2])]
        else:
            arguments = [self.expression(argument) for argument in node.args]
        return self.checked(lambda: function.build(*arguments), node, f"call to {name}()")

    def table(self, abscissae_node: ast.AST, ordinates_node: ast.AST) -> tuple[list, list]:
        """The two point lists of interp(x, [x0, x1, ...], [y0, y1, ...])."""
        lists = []
        for node in (abscissae_node, ordinates_node):
            if not isinstance(node, (ast.List, ast.Tuple)):
                raise self.fail(
                    EquationSyntaxError,
                    "interp(x, [x0, x1, ...], [y0, y1, ...]) takes its table as two lists",
                    node,
                    construct="interp table",
                )
            lists.append([self.expression(element) for element in node.elts])
        abscissae, ordinates = lists
        if len(abscissae) < 2 or len(abscissae) != len(ordinates):
            raise self.fail(
                EquationSyntaxError,
                f"interp needs two lists of equal length >= 2, got {len(abscissae)} and {len(ordinates)}",
                abscissae_node,
                construct="interp table",
            )
        numeric = [a for a in abscissae if a.is_Number]
        if len(numeric) == len(abscissae) and any(
            b <= a for a, b in zip(numeric, numeric[1:], strict=False)
        ):
            raise self.fail(
                EquationSyntaxError,
                "interp's x points must increase strictly",
                abscissae_node,
                construct="interp table",
            )
        return abscissae, ordinates

    def condition(self, node: ast.AST) -> sympy.Basic:
        if isinstance(node, ast.BoolOp):
            parts = [self.condition(value) for value in node.values]
            combine = sympy.And if isinstance(node.op, ast.And) else sympy.Or
            return self.checked(lambda: combine(*parts), node, "condition")
        if isinstance(node, ast.Compare):
            operands = [self.expression(node.left)] + [
                self.expression(comparator) for comparator in node.comparators
            ]
            relations = []
            for index, operator in enumerate(node.ops):
                relation = _COMPARISONS.get(type(operator))
                if relation is None:
                    symbol = _OPERATOR_SYMBOLS.get(type(operator), type(operator).__name__)
                    raise self.fail(
                        EquationSyntaxError,
                        f"the comparison '{symbol}' is not allowed",
                        node,
                        hint="use <, <=, > or >=; exact equality of real numbers is fragile",
                    )
                left, right = operands[index], operands[index + 1]
                relations.append(
                    self.checked(
                        lambda relation=relation, left=left, right=right: relation(left, right),
                        node,
                        "comparison",
                    )
                )
            return relations[0] if len(relations) == 1 else sympy.And(*relations)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            raise self.fail(
                EquationSyntaxError,
                "the operator 'not' is not allowed",
                node,
                hint="write the opposite comparison instead",
            )
        raise self.fail(
            EquationSyntaxError,
            "the condition of ifelse(...) must be a comparison",
            node,
            hint="write ifelse(x < 0, value_if_true, value_if_false)",
        )


def _suggestion(word: str, candidates: list[str], count: int = 6) -> str:
    """A did-you-mean, if any candidate is close, and the closest allowed names."""
    if not candidates:
        return "no names are allowed here"
    close = difflib.get_close_matches(word, candidates, n=1)
    ranked = sorted(
        candidates, key=lambda name: (-difflib.SequenceMatcher(None, word, name).ratio(), name)
    )
    shown = ", ".join(ranked[:count]) + (", ..." if len(ranked) > count else "")
    prefix = f"did you mean '{close[0]}'? " if close else ""
    return f"{prefix}allowed: {shown}"


def _as_text(text: object, where: Location, kind: str) -> str:
    # YAML reads "0" or "1.5" as numbers; an expression that is just a number is fine.
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return repr(text)
    if not isinstance(text, str):
        raise EquationSyntaxError(
            f"an {kind} must be text, not {type(text).__name__}",
            location=where,
            hint="write it as a string, quoting it if YAML reads it as something else",
        )
    return text


def parse_expression(
    text: str, names: Mapping[str, sympy.Expr], where: Location | None = None
) -> sympy.Expr:
    """Parse an expression written as text, allowing only whitelisted names and functions.

    Parameters
    ----------
    text:
        The expression, e.g. ``"0.5*m*v**2"``. An int or float (as YAML may give)
        is accepted as its own text.
    names:
        The identifiers the text may use, mapped to sympy expressions. Dotted
        keys such as ``"flange.s"`` match the text ``flange.s``. These take
        precedence over ``time``, ``pi`` and ``e``.
    where:
        The file, line and component, named in every error message.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ForbiddenNameError
        For a name or function outside the whitelist, or any name starting with
        ``__``; the hint lists the closest allowed names.
    EquationSyntaxError
        For text that does not parse (with the column), or a construct outside
        the language (strings, subscripts, lambdas, keyword arguments, ...), a
        wrong number of arguments, a division by zero or an imaginary constant.
    """
    where = where or Location()
    text = _as_text(text, where, "expression")
    parser = _Parser(text, 0, names, where, "expression")
    if _LONE_EQUALS.search(text):
        raise parser.fail(
            EquationSyntaxError,
            "an expression cannot contain '='",
            offset=_LONE_EQUALS.search(text).start(),
            hint="an equation belongs in the equations list; keyword arguments are not allowed",
        )
    return parser.parse(text, "the expression")


def parse_equation(
    text: str, names: Mapping[str, sympy.Expr], where: Location | None = None
) -> sympy.Expr:
    """Parse an equation ``lhs = rhs`` written as text and return its residual ``lhs - rhs``.

    Parameters
    ----------
    text:
        The equation; it must contain exactly one ``=`` that is not part of
        ``==``, ``<=``, ``>=`` or ``!=``. Each side is parsed as by
        :func:`parse_expression`.
    names:
        As for :func:`parse_expression`.
    where:
        The file, line and component, named in every error message.

    Returns
    -------
    sympy.Expr
        ``lhs - rhs``.

    Raises
    ------
    ForbiddenNameError, EquationSyntaxError
        As for :func:`parse_expression`; also :class:`EquationSyntaxError` when
        the text has no ``=``, or more than one.
    """
    where = where or Location()
    text = _as_text(text, where, "equation")
    equals = [match.start() for match in _LONE_EQUALS.finditer(text)]
    if len(equals) != 1:
        parser = _Parser(text, 0, names, where, "equation")
        if not equals:
            hint = "write a single '=', not '=='" if "==" in text else "write lhs = rhs"
            raise parser.fail(
                EquationSyntaxError, "an equation needs one '=' between its sides", hint=hint
            )
        raise parser.fail(
            EquationSyntaxError,
            f"an equation has exactly one '=', but this has {len(equals)}",
            offset=equals[1],
            hint="keyword arguments such as f(a=1) are not allowed",
        )
    split = equals[0]
    left = _Parser(text, 0, names, where, "equation").parse(text[:split], "the left side")
    right = _Parser(text, split + 1, names, where, "equation").parse(
        text[split + 1 :], "the right side"
    )
    return left - right
