"""A whitelist parser for answers typed in the exam's notation, in ASCII (issue 6).

The student's text is never handed to eval, exec, sympify or parse_expr: a small
tokenizer and a precedence-climbing parser build sympy objects directly from a
fixed vocabulary. Every bound (length, nesting, node count, number and exponent
size) is checked while parsing, before sympy gets to evaluate anything costly.

Grammar (``^`` and ``**`` are the same right-associative power; unary minus binds
looser than power, so ``-q1^2`` is ``-(q1^2)``, as in the exam)::

    expr    := term (("+" | "-") term)*
    term    := unary (("*" | "/") unary)*
    unary   := ("+" | "-") unary | power
    power   := atom (("^" | "**") unary)?
    atom    := NUMBER | NAME | FUNCTION "(" expr ")" | "(" expr ")"
"""

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction

import sympy as sp

from app import symbols as s

# The bounds, all checked before any costly sympy work.
MAX_LENGTH = 2000  # characters
MAX_DEPTH = 40  # nested parentheses, calls, unary signs and powers
MAX_NODES = 400  # numbers, names, operators and calls
MAX_DIGITS = 30  # digits in one number literal
MAX_EXPONENT = 64  # |exponent| when the exponent is a number
MAX_COMBINED_EXPONENT = 256  # |exponent| after sympy merges powers: (q2^16)^16 = q2^256
MAX_NUMBER_BITS = 4096  # size of an exact number produced by a power of numbers

# The vocabulary: the exam's symbols, the shorthand s1 c1, pi, and five functions.
NAMES: dict[str, sp.Basic] = {name: s.BY_NAME[name] for name in s.BY_NAME}
NAMES["pi"] = sp.pi
SHORTHAND: dict[str, sp.Basic] = {"s1": sp.sin(s.q1), "c1": sp.cos(s.q1)}
FUNCTIONS = {"sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "sqrt": sp.sqrt, "exp": sp.exp}
OPERATORS = ("+", "-", "*", "/", "^", "**", "(", ")")

# Characters students paste from formula editors, with the ASCII to type instead.
UNICODE_HINTS = {
    "\u2212": "-",
    "\u2013": "-",
    "\u00d7": "*",
    "\u00b7": "*",
    "\u22c5": "*",
    "\u00f7": "/",
    "\u03c0": "pi",
    "\u00b2": "^2",
    "\u00b3": "^3",
    "\u03c4": "tau",
    "\u221a": "sqrt(...)",
}


CONSTANTS: dict[str, sp.Basic] = {"pi": sp.pi}
# The exam's vocabulary: its symbols and the shorthand s1, c1 (pi comes with every vocabulary).
EXAM_VOCABULARY: dict[str, sp.Basic] = {**s.BY_NAME, **SHORTHAND}


def vocabulary(names: Mapping[str, sp.Basic] | None = None) -> dict[str, sp.Basic]:
    """The names an answer may use, to their sympy values: `names` (default: the exam's) and pi."""
    chosen = EXAM_VOCABULARY if names is None else names
    for name in chosen:
        if not _is_name(name) or name in FUNCTIONS or name in CONSTANTS:
            raise ValueError(f"{name!r} cannot be a name of the vocabulary (not an identifier, or reserved)")
    return {**chosen, **CONSTANTS}


def _is_name(word: str) -> bool:
    """Whether the tokenizer reads `word` as one name: ASCII letters, digits and _, not a digit first."""
    return re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", word) is not None


def allowed_names(names: Mapping[str, sp.Basic] | None = None) -> list[str]:
    """Every name an answer may use: the vocabulary's symbols (and shorthand), pi and the functions."""
    return [*vocabulary(names), *FUNCTIONS]


@dataclass
class AnswerSyntaxError(ValueError):
    """The answer text breaks a rule of the syntax; ``column`` is 1-based."""

    column: int
    rule: str
    message: str
    allowed: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        return f"column {self.column}: {self.message}"


@dataclass(frozen=True)
class Token:
    """One lexeme: kind is 'number', 'name', 'op' or 'end'; column is 1-based."""

    kind: str
    text: str
    column: int


def tokenize(text: str) -> list[Token]:
    """Split the text into numbers, names and operators; refuse any other character."""
    if len(text) > MAX_LENGTH:
        raise AnswerSyntaxError(
            MAX_LENGTH + 1, "max_length", f"the answer is longer than {MAX_LENGTH} characters"
        )
    tokens: list[Token] = []
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        col = i + 1
        if ch in " \t\r\n":
            i += 1
        elif ch.isascii() and (ch.isdigit() or (ch == "." and i + 1 < n and text[i + 1].isdigit())):
            j = i
            while j < n and text[j].isascii() and text[j].isdigit():
                j += 1
            if j < n and text[j] == ".":
                j += 1
                while j < n and text[j].isascii() and text[j].isdigit():
                    j += 1
            literal = text[i:j]
            if sum(d.isdigit() for d in literal) > MAX_DIGITS:
                raise AnswerSyntaxError(col, "max_digits", f"a number has more than {MAX_DIGITS} digits")
            if j < n and text[j] == ".":
                raise AnswerSyntaxError(j + 1, "number", "a number has two decimal points")
            tokens.append(Token("number", literal, col))
            i = j
        elif ch.isascii() and (ch.isalpha() or ch == "_"):
            j = i
            while j < n and text[j].isascii() and (text[j].isalnum() or text[j] == "_"):
                j += 1
            tokens.append(Token("name", text[i:j], col))
            i = j
        elif text.startswith("**", i):
            tokens.append(Token("op", "**", col))
            i += 2
        elif ch in "+-*/^()":
            tokens.append(Token("op", ch, col))
            i += 1
        else:
            raise _bad_character(ch, col)
    tokens.append(Token("end", "", n + 1))
    return tokens


def _bad_character(ch: str, col: int) -> AnswerSyntaxError:
    """The error for a character outside the syntax, with the ASCII to use if we know it."""
    shown = repr(ch) if ch.isprintable() else f"U+{ord(ch):04X}"
    hint = UNICODE_HINTS.get(ch)
    if hint:
        message = f"character {shown} is not allowed: type {hint!r} instead"
    elif ch == ".":
        message = "'.' is only allowed inside a number such as 0.5 (no attribute access)"
    elif ch == ",":
        message = "',' is not allowed: each function takes one argument and answers are single expressions"
    elif ch == "=":
        message = "'=' is not allowed: type only the right-hand side"
    else:
        message = f"character {shown} is not allowed; use + - * / ^ ** ( ), numbers and the allowed names"
    return AnswerSyntaxError(col, "character", message)


class _Parser:
    """Precedence climbing over the token list, counting depth and nodes as it goes."""

    def __init__(self, tokens: list[Token], names: dict[str, sp.Basic]):
        self.tokens = tokens
        self.names = names
        self.pos = 0
        self.depth = 0
        self.nodes = 0

    # -- bookkeeping -------------------------------------------------------
    def peek(self) -> Token:
        return self.tokens[self.pos]

    def advance(self) -> Token:
        tok = self.tokens[self.pos]
        self.pos += 1
        return tok

    def count(self, tok: Token) -> None:
        self.nodes += 1
        if self.nodes > MAX_NODES:
            raise AnswerSyntaxError(tok.column, "max_nodes", f"the answer has more than {MAX_NODES} parts")

    def enter(self, tok: Token) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise AnswerSyntaxError(
                tok.column, "max_depth", f"the answer nests deeper than {MAX_DEPTH} levels"
            )

    def leave(self) -> None:
        self.depth -= 1

    # -- grammar -------------------------------------------------------------
    def parse(self) -> sp.Basic:
        if self.peek().kind == "end":
            raise AnswerSyntaxError(1, "empty", "the answer is empty: type an expression such as m2*q2^2")
        expr = self.expr()
        tok = self.peek()
        if tok.kind != "end":
            raise self.unexpected(tok)
        return expr

    def expr(self) -> sp.Basic:
        left = self.term()
        while self.peek().text in ("+", "-") and self.peek().kind == "op":
            op = self.advance()
            self.count(op)
            right = self.term()
            left = sp.Add(left, right) if op.text == "+" else sp.Add(left, -right)
        return left

    def term(self) -> sp.Basic:
        left = self.unary()
        while self.peek().text in ("*", "/") and self.peek().kind == "op":
            op = self.advance()
            self.count(op)
            right = self.unary()
            if op.text == "*":
                left = sp.Mul(left, right)
            else:
                if right == 0:
                    raise AnswerSyntaxError(op.column, "division_by_zero", "division by zero")
                left = sp.Mul(left, _power(right, sp.Integer(-1), op))
        return left

    def unary(self) -> sp.Basic:
        tok = self.peek()
        if tok.kind == "op" and tok.text in ("+", "-"):
            self.advance()
            self.count(tok)
            self.enter(tok)
            operand = self.unary()
            self.leave()
            return -operand if tok.text == "-" else operand
        return self.power()

    def power(self) -> sp.Basic:
        base = self.atom()
        tok = self.peek()
        if tok.kind == "op" and tok.text in ("^", "**"):
            self.advance()
            self.count(tok)
            self.enter(tok)
            exponent = self.unary()  # right-associative: a^b^c = a^(b^c); a^-1 allowed
            self.leave()
            return _power(base, exponent, tok)
        return base

    def atom(self) -> sp.Basic:
        tok = self.advance()
        if tok.kind == "number":
            self.count(tok)
            exact = Fraction(tok.text)  # digits and one '.': exact, so 0.5 is 1/2
            node: sp.Basic = sp.Rational(exact.numerator, exact.denominator)
        elif tok.kind == "name":
            self.count(tok)
            node = self.name(tok)
        elif tok.kind == "op" and tok.text == "(":
            self.enter(tok)
            node = self.expr()
            self.expect_close(tok)
            self.leave()
        else:
            raise self.unexpected(tok)
        nxt = self.peek()
        if nxt.kind == "name" and nxt.text not in self.names and nxt.text not in FUNCTIONS:
            raise self.unknown_name(nxt)  # more useful than "missing operator" before it
        if nxt.kind in ("number", "name") or (nxt.kind == "op" and nxt.text == "("):
            raise AnswerSyntaxError(
                nxt.column,
                "implicit_multiplication",
                f"missing operator before {nxt.text!r}: implicit multiplication is not allowed, "
                f"write {tok.text if tok.kind != 'op' else '(...)'}*{nxt.text}",
            )
        return node

    def name(self, tok: Token) -> sp.Basic:
        word = tok.text
        if word in FUNCTIONS:
            opening = self.advance()
            if opening.kind != "op" or opening.text != "(":
                raise AnswerSyntaxError(
                    opening.column,
                    "function_call",
                    f"{word} is a function: write {word}(...) with parentheses",
                )
            self.enter(opening)
            argument = self.expr()
            self.expect_close(opening)
            self.leave()
            return FUNCTIONS[word](argument)
        if word in self.names:
            return self.names[word]
        raise self.unknown_name(tok)

    def expect_close(self, opening: Token) -> None:
        tok = self.advance()
        if tok.kind == "op" and tok.text == ")":
            return
        if tok.kind == "end":
            raise AnswerSyntaxError(
                opening.column,
                "parentheses",
                f"the parenthesis opened at column {opening.column} is not closed",
            )
        raise self.unexpected(tok)

    def unknown_name(self, tok: Token) -> AnswerSyntaxError:
        """The error for a name outside the vocabulary, listing every allowed one."""
        allowed = [*self.names, *FUNCTIONS]
        return AnswerSyntaxError(
            tok.column,
            "unknown_name",
            f"unknown name {tok.text!r}; allowed names: {', '.join(allowed)}",
            allowed,
        )

    def unexpected(self, tok: Token) -> AnswerSyntaxError:
        if tok.kind == "end":
            return AnswerSyntaxError(
                tok.column, "incomplete", "the answer ends too early: an operand is missing"
            )
        if tok.text == ")":
            return AnswerSyntaxError(tok.column, "parentheses", "')' without a matching '('")
        return AnswerSyntaxError(tok.column, "syntax", f"unexpected {tok.text!r}")


def _power(base: sp.Basic, exponent: sp.Basic, tok: Token) -> sp.Basic:
    """base^exponent, refused before sympy evaluates it if the exponent or the result is too large."""
    if exponent.is_Number:
        if abs(exponent) > MAX_EXPONENT:
            raise AnswerSyntaxError(
                tok.column, "max_exponent", f"a numeric exponent must be at most {MAX_EXPONENT} in size"
            )
        # sympy raises every number inside the base to the exponent ((10 q1)^3 = 1000 q1^3):
        # bound the size of what it would compute.
        bits = max((_bits(r) for r in base.atoms(sp.Rational)), default=1)
        if bits * abs(exponent) > MAX_NUMBER_BITS:
            raise AnswerSyntaxError(tok.column, "max_number", "this power of a number is too large")
        if base == 0 and exponent.is_negative:
            raise AnswerSyntaxError(tok.column, "division_by_zero", "division by zero")
    result = sp.Pow(base, exponent)
    _check_combined_exponents(result, tok.column)
    return result


def _check_combined_exponents(expr: sp.Basic, column: int) -> None:
    """Refuse powers whose merged numeric exponent is too large ((q1^64)^64 is q1^4096)."""
    for power in expr.atoms(sp.Pow):
        if power.exp.is_Number and abs(power.exp) > MAX_COMBINED_EXPONENT:
            raise AnswerSyntaxError(
                column,
                "max_exponent",
                f"the powers combine to an exponent of {power.exp}, more than {MAX_COMBINED_EXPONENT}",
            )


def _bits(r: sp.Rational) -> int:
    """Bit size of an exact number's numerator or denominator, whichever is larger."""
    return max(abs(r.p).bit_length(), r.q.bit_length())


def parse(text: str, names: Mapping[str, sp.Basic] | None = None) -> sp.Basic:
    """The sympy expression of an answer text; raises AnswerSyntaxError naming the column and rule.

    `names` maps the allowed names to sympy values (any robot's l3, m4, q3, ...); it replaces the
    exam's symbols and shorthand, while pi and the functions stay.
    """
    if not isinstance(text, str):
        raise AnswerSyntaxError(1, "type", "the answer must be a string")
    expr = _Parser(tokenize(text), vocabulary(names)).parse()
    _check_combined_exponents(expr, 1)  # products merge powers too: q2^64*q2^64*q2^64*q2^64*q2^64
    if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        raise AnswerSyntaxError(
            1, "undefined", "the answer is undefined (a division by zero, e.g. tan(pi/2))"
        )
    return expr
