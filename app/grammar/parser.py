"""A whitelist parser for answers typed in the exam's notation.

The student's text is never handed to eval, exec, sympify or parse_expr: a small
tokenizer and a precedence-climbing parser build sympy objects directly from a
fixed vocabulary. Every bound (length, nesting, node count, size of every exact
number, exponents) is checked while building, before sympy evaluates anything
costly: a short text can never make sympy multiply, factor or print huge numbers.

Grammar (``^`` and ``**`` are the same right-associative power; unary minus binds
looser than power, so ``-q1^2`` is ``-(q1^2)``, as in the exam)::

    expr     := term (("+" | "-") term)*
    term     := unary (("*" | "/") unary | implicit)*
    implicit := power              (juxtaposition: 2q1, 2(q1+1), (q1+1)(q2-1), m2 q2)
    unary    := ("+" | "-") unary | power
    power    := atom (("^" | "**") unary | SUPERSCRIPT)?
    atom     := NUMBER | NAME | FUNCTION "(" expr ")" | "atan2(" expr "," expr ")" | "(" expr ")"
    NUMBER   := digits ["." digits] [("e" | "E") ["+" | "-"] digits]   (read exactly)
    NAME     := the longest run of ASCII letters, digits and "_" (dc1 is one name, never d*c1)

Decisions on what students type; each is also served by
``GET /api/check/grammar`` (see ``grammar()``):

- scientific notation: accepted and exact (1e-4 = 1/10000, 5.1e-2, 3E2 = 300). A number
  takes the ``e`` only when digits follow it, so ``2e-1`` is 0.2: for 2*e - 1 type that.
- implicit multiplication: accepted where it reads one way, with the precedence of ``*``:
  a number, name or ``)`` followed by a name or ``(`` (``2q1``, ``2(q1+1)``,
  ``(q1+1)(q2-1)``, ``cos(q1)(q2+1)``, ``m2 q2``; a symbol is never a function, so
  ``m2(l1+q2)`` is m2*(l1+q2)). Refused, with what to type, where it reads two ways:
  after a division's operand (``1/2q1``: (1/2)*q1 or 1/(2*q1)?), after an exponent typed
  with ^ (``q1^2q2``: q1^2*q2 or q1^(2*q2)?), and a number after anything (``q1 2``).
  Names are never split: ``m2q2`` is an unknown name, and the error suggests ``m2*q2``.
- Unicode: accepted as the ASCII it stands for: minus sign U+2212 and en dash as ``-``,
  ``×`` ``·`` ``⋅`` as ``*``, ``÷`` as ``/``, ``π`` as ``pi``, superscripts ``²`` ``³``
  ``⁻¹`` ... as exponents, no-break space as space. Other characters (``√``, Greek
  letters) are refused with the ASCII to type.
- names: ``abs``, ``ln`` (natural logarithm), ``atan``, ``atan2(y, x)``, ``sec``, ``csc``,
  ``cot``, ``sinh``, ``cosh``, ``tanh`` and the constant ``e`` (Euler's number) are
  accepted. ``log`` is refused (natural or base 10? type ln(x), or ln(x)/ln(10)); so are
  ``sin q1`` (type sin(q1)) and ``sin^2(q1)`` (type sin(q1)^2).
"""

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction

import sympy as sp
from sympy.calculus.accumulationbounds import AccumBounds

# The bounds, all checked before any costly sympy work.
MAX_LENGTH = 2000  # characters
MAX_DEPTH = 40  # nested parentheses, calls, unary signs and powers
MAX_NODES = 400  # numbers, names, operators and calls
MAX_DIGITS = 30  # digits in one number literal
MAX_DECIMAL_EXPONENT = 99  # |n| in 1e-n
MAX_EXPONENT = 64  # |exponent| when the exponent is a number
MAX_COMBINED_EXPONENT = 256  # |exponent| after sympy merges powers: (q2^16)^16 = q2^256
MAX_NUMBER_BITS = 512  # size of any exact number the answer produces (about 150 digits)
MAX_ROOT_BITS = 128  # size of an exact number under a root or fractional power (sympy factors it)
# exp, sinh, cosh and a number to a symbolic power grow exponentially: nested, or of a large constant,
# their value has more digits than any evaluation can reduce (cos(exp(exp(20))) needs the 2e8 digits
# of exp(exp(20)) to find its angle). No exam answer needs either.
MAX_GROWTH_NUMBER = 10_000  # |number| in a growing function's constant argument (exp(1e4): 4343 digits)

UNDEFINED = "the answer is undefined (a division by zero, e.g. tan(pi/2))"
CONSTANTS: dict[str, sp.Basic] = {"pi": sp.pi, "e": sp.E}
FUNCTIONS = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "sec": sp.sec,
    "csc": sp.csc,
    "cot": sp.cot,
    "atan": sp.atan,
    "sinh": sp.sinh,
    "cosh": sp.cosh,
    "tanh": sp.tanh,
    "sqrt": sp.sqrt,
    "exp": sp.exp,
    "ln": sp.log,
    "abs": sp.Abs,
    "sign": sp.sign,  # Coulomb friction's sign(dq1), as a model with friction writes it
}
TWO_ARGUMENT_FUNCTIONS = {"atan2": sp.atan2}  # atan2(y, x), the angle of the point (x, y)
OPERATORS = ("+", "-", "*", "/", "^", "**", "(", ")", ",")

# Names other systems use, refused with what to type here.
REFUSED_NAMES = {
    "log": "log is ambiguous (natural or base 10?): type ln(x) for the natural logarithm, ln(x)/ln(10) for base 10",
    "arctan": "type atan(x)",
    "sen": "type sin(x)",
    "tg": "type tan(x)",
    "E": "Euler's number is e (lower case); 3E2 is 300 only right after digits",
    "Pi": "type pi",
    "PI": "type pi",
    "i": "answers are real expressions: there is no imaginary unit",
    "I": "answers are real expressions: there is no imaginary unit",
}

# Characters read as the ASCII they stand for.
UNICODE_READ = {
    "\u2212": "-",  # minus sign
    "\u2013": "-",  # en dash, as PDFs print a minus
    "\u00d7": "*",
    "\u00b7": "*",
    "\u22c5": "*",
    "\u00f7": "/",
    "\u03c0": "pi",
    "\u00a0": " ",
}
SUPERSCRIPTS = {
    "\u2070": "0",
    "\u00b9": "1",
    "\u00b2": "2",
    "\u00b3": "3",
    "\u2074": "4",
    "\u2075": "5",
    "\u2076": "6",
    "\u2077": "7",
    "\u2078": "8",
    "\u2079": "9",
    "\u207b": "-",
    "\u207a": "+",
}
# Characters refused, with the ASCII to type instead.
UNICODE_HINTS = {
    "\u221a": "sqrt(...)",
    "\u03c4": "tau_max1 (or the name of the quantity)",
    "\u03b8": "q1",
    "\u2217": "*",
    "\u2044": "/",
}


RESERVED = {*CONSTANTS, *FUNCTIONS, *TWO_ARGUMENT_FUNCTIONS}


def vocabulary(names: Mapping[str, sp.Basic]) -> dict[str, sp.Basic]:
    """The names an answer may use, to their sympy values: `names` (a robot's, an exam's), pi and e."""
    for name in names:
        if not _is_name(name) or name in RESERVED:
            raise ValueError(f"{name!r} cannot be a name of the vocabulary (not an identifier, or reserved)")
    return {**names, **CONSTANTS}


def _is_name(word: str) -> bool:
    """Whether the tokenizer reads `word` as one name: ASCII letters, digits and _, not a digit first."""
    return re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", word) is not None


def allowed_names(names: Mapping[str, sp.Basic]) -> list[str]:
    """Every name an answer may use: the vocabulary's symbols (and shorthand), pi, e and the functions."""
    return [*vocabulary(names), *FUNCTIONS, *TWO_ARGUMENT_FUNCTIONS]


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
    """One lexeme: kind is 'number', 'name', 'op', 'sup' (a superscript exponent) or 'end'."""

    kind: str
    text: str
    column: int  # 1-based, in the text as typed


_NUMBER = r"([0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE]([+-]?[0-9]+))?"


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
        read = UNICODE_READ.get(ch)
        if ch in " \t\r\n" or read == " ":
            i += 1
        elif read is not None:
            tokens.append(Token("name" if read.isalpha() else "op", read, col))
            i += 1
        elif ch in SUPERSCRIPTS:
            j = i
            while j < n and text[j] in SUPERSCRIPTS:
                j += 1
            digits = "".join(SUPERSCRIPTS[c] for c in text[i:j])
            if not re.fullmatch(r"[+-]?\d{1,3}", digits):
                raise AnswerSyntaxError(col, "superscript", "a superscript exponent is digits, with ⁻ first")
            tokens.append(Token("sup", digits, col))
            i = j
        elif ch.isascii() and (ch.isdigit() or (ch == "." and i + 1 < n and text[i + 1] in "0123456789")):
            match = re.match(_NUMBER, text[i:])
            assert match is not None  # the branch starts at a digit, or a point and a digit
            literal = match.group(0)
            mantissa = match.group(1)
            if sum(d.isdigit() for d in mantissa) > MAX_DIGITS:
                raise AnswerSyntaxError(col, "max_digits", f"a number has more than {MAX_DIGITS} digits")
            if match.group(2) is not None and abs(int(match.group(2))) > MAX_DECIMAL_EXPONENT:
                raise AnswerSyntaxError(
                    col,
                    "max_exponent",
                    f"a power of ten must be within 1e-{MAX_DECIMAL_EXPONENT}..1e{MAX_DECIMAL_EXPONENT}",
                )
            j = i + match.end()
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
        elif ch in "+-*/^(),":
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
        message = f"character {shown} is not allowed: type {hint} instead"
    elif ch == ".":
        message = "'.' is only allowed inside a number such as 0.5 (no attribute access)"
    elif ch == "=":
        message = "'=' is not allowed: type only the right-hand side"
    elif ch.isalpha():
        message = f"character {shown} is not allowed: names are ASCII letters and digits, such as q1 or dq2"
    else:
        message = (
            f"character {shown} is not allowed; use + - * / ^ ** ( ), ASCII numbers and the allowed names"
        )
    return AnswerSyntaxError(col, "character", message)


def _number(literal: str) -> sp.Rational:
    """A decimal literal, exactly: 0.5 is 1/2 and 5.1e-2 is 51/1000."""
    mantissa, _, exponent = literal.lower().partition("e")
    exact = Fraction(mantissa) * Fraction(10) ** int(exponent or 0)
    return sp.Rational(exact.numerator, exact.denominator)


class _Parser:
    """Precedence climbing over the token list, counting depth and nodes as it goes."""

    def __init__(self, tokens: list[Token], names: dict[str, sp.Basic]):
        self.tokens = tokens
        self.names = names
        self.pos = 0
        self.depth = 0
        self.nodes = 0
        self.after_caret = False  # the factor just parsed ended with a ^ exponent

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

    def is_op(self, *texts: str) -> bool:
        tok = self.peek()
        return tok.kind == "op" and tok.text in texts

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
        while self.is_op("+", "-"):
            op = self.advance()
            self.count(op)
            right = self.term()
            signed = right if op.text == "+" else _built(sp.Mul, (sp.Integer(-1), right), op)
            left = _built(sp.Add, (left, signed), op)
        return left

    def term(self) -> sp.Basic:
        left = self.unary()
        divided: Token | None = None  # the '/' whose operand was just parsed
        while True:
            tok = self.peek()
            if tok.kind == "op" and tok.text in ("*", "/"):
                self.advance()
                self.count(tok)
                right = self.unary()
                if tok.text == "*":
                    left = _built(sp.Mul, (left, right), tok)
                    divided = None
                else:
                    if right == 0:
                        raise AnswerSyntaxError(tok.column, "division_by_zero", "division by zero")
                    inverse = _power(right, sp.Integer(-1), tok)
                    left = _built(sp.Mul, (left, inverse), tok)
                    divided = tok
                continue
            if tok.kind == "number":
                raise AnswerSyntaxError(
                    tok.column,
                    "implicit_multiplication",
                    f"missing operator before the number {tok.text!r}: type * (a product) or ^ (a power) before it",
                )
            if not (tok.kind == "name" or (tok.kind == "op" and tok.text == "(")):
                return left
            self.implicit_allowed(tok, divided)
            self.count(tok)
            right = self.power()
            left = _built(sp.Mul, (left, right), tok)
            divided = None

    def implicit_allowed(self, tok: Token, divided: Token | None) -> None:
        """Refuse a juxtaposition that reads two ways; unknown names get their own error first."""
        if tok.kind == "name" and tok.text not in {*self.names, *FUNCTIONS, *TWO_ARGUMENT_FUNCTIONS}:
            raise self.unknown_name(tok)
        if divided is not None:
            raise AnswerSyntaxError(
                tok.column,
                "ambiguous",
                f"ambiguous product after the division at column {divided.column}: type (a/b)*c or a/(b*c)",
            )
        if self.after_caret:
            raise AnswerSyntaxError(
                tok.column,
                "ambiguous",
                f"ambiguous product after an exponent: type * before {tok.text!r} (q1^2*q2), "
                "or put the whole exponent in parentheses (q1^(2*q2))",
            )

    def unary(self) -> sp.Basic:
        tok = self.peek()
        if tok.kind == "op" and tok.text in ("+", "-"):
            self.advance()
            self.count(tok)
            self.enter(tok)
            operand = self.unary()
            self.leave()
            return _built(sp.Mul, (sp.Integer(-1), operand), tok) if tok.text == "-" else operand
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
            result = _power(base, exponent, tok)
            self.after_caret = True
            return result
        if tok.kind == "sup":
            self.advance()
            self.count(tok)
            result = _power(base, sp.Integer(int(tok.text)), tok)
            if self.peek().kind == "sup":
                raise AnswerSyntaxError(self.peek().column, "superscript", "two superscripts in a row")
            self.after_caret = False  # a superscript ends by itself: q1²q2 reads one way
            return result
        self.after_caret = False
        return base

    def atom(self) -> sp.Basic:
        tok = self.advance()
        if tok.kind == "number":
            self.count(tok)
            node: sp.Basic = _number(tok.text)
            _check_number_size(node, tok.column)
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
        return node

    def name(self, tok: Token) -> sp.Basic:
        word = tok.text
        if word in FUNCTIONS or word in TWO_ARGUMENT_FUNCTIONS:
            return self.call(tok)
        if word in self.names:
            return self.names[word]
        raise self.unknown_name(tok)

    def call(self, tok: Token) -> sp.Basic:
        """FUNCTION(expr), or atan2(expr, expr)."""
        word = tok.text
        opening = self.advance()
        if opening.kind == "op" and opening.text in ("^", "**"):
            raise AnswerSyntaxError(
                opening.column,
                "function_call",
                f"type the power after the call: {word}(x)^2, not {word}^2(x)",
            )
        if opening.kind != "op" or opening.text != "(":
            raise AnswerSyntaxError(
                opening.column, "function_call", f"{word} is a function: type {word}(...) with parentheses"
            )
        self.enter(opening)
        arguments = [self.expr()]
        if word in TWO_ARGUMENT_FUNCTIONS:
            comma = self.advance()
            if comma.kind != "op" or comma.text != ",":
                raise AnswerSyntaxError(
                    comma.column, "function_call", f"{word} takes two arguments: {word}(y, x)"
                )
            self.count(comma)
            arguments.append(self.expr())
        self.expect_close(opening)
        self.leave()
        function = FUNCTIONS.get(word) or TWO_ARGUMENT_FUNCTIONS[word]
        return _built(function, tuple(arguments), tok, root=word == "sqrt")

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
        """The error for a name outside the vocabulary, listing every allowed one (and a guess)."""
        allowed = [*self.names, *FUNCTIONS, *TWO_ARGUMENT_FUNCTIONS]
        if tok.text in REFUSED_NAMES:
            return AnswerSyntaxError(
                tok.column,
                "refused_name",
                f"{tok.text!r} is not accepted: {REFUSED_NAMES[tok.text]}",
                allowed,
            )
        split = _split_into_names(tok.text, [*self.names, *FUNCTIONS])
        guess = f" (did you mean {'*'.join(split)}? a name is never split)" if split else ""
        return AnswerSyntaxError(
            tok.column,
            "unknown_name",
            f"unknown name {tok.text!r}{guess}; allowed names: {', '.join(allowed)}",
            allowed,
        )

    def unexpected(self, tok: Token) -> AnswerSyntaxError:
        if tok.kind == "end":
            return AnswerSyntaxError(
                tok.column, "incomplete", "the answer ends too early: an operand is missing"
            )
        if tok.text == ")":
            return AnswerSyntaxError(tok.column, "parentheses", "')' without a matching '('")
        if tok.text == ",":
            return AnswerSyntaxError(
                tok.column,
                "character",
                "',' only separates the two arguments of atan2(y, x); an answer is one expression",
            )
        if tok.kind == "sup":
            return AnswerSyntaxError(tok.column, "superscript", "a superscript needs something before it")
        return AnswerSyntaxError(tok.column, "syntax", f"unexpected {tok.text!r}")


def _split_into_names(word: str, names: list[str]) -> list[str]:
    """`word` as two or more known names in a row (m2q2 -> [m2, q2]), longest first; [] if none."""
    if len(word) > 40:
        return []
    by_length = sorted(names, key=len, reverse=True)

    def split(rest: str) -> list[str] | None:
        if not rest:
            return []
        for name in by_length:
            if rest.startswith(name):
                tail = split(rest[len(name) :])
                if tail is not None:
                    return [name, *tail]
        return None

    parts = split(word)
    return parts if parts and len(parts) > 1 else []


def _bits(r: sp.Rational) -> int:
    """Bit size of an exact number's numerator or denominator, whichever is larger."""
    return max(abs(int(r.p)).bit_length(), int(r.q).bit_length())


def _number_bits(expr: sp.Basic) -> int:
    """The size of the largest exact number inside an expression."""
    return max((_bits(r) for r in expr.atoms(sp.Rational)), default=1)


def _check_number_size(expr: sp.Basic, column: int) -> None:
    if _number_bits(expr) > MAX_NUMBER_BITS:
        raise AnswerSyntaxError(
            column,
            "max_number",
            f"an exact number in the answer would exceed {MAX_NUMBER_BITS} bits (about 150 digits)",
        )


def _built(build, operands: tuple[sp.Basic, ...], tok: Token, root: bool = False) -> sp.Basic:
    """build(*operands), after bounding the exact numbers sympy would compute on construction.

    sympy multiplies numbers as it builds, so the sum of the operands' number sizes bounds
    the result's; under a root (sqrt) sympy factors a number, so that bound is stricter.
    """
    sizes = [_number_bits(op) for op in operands]
    if sum(sizes) > MAX_NUMBER_BITS:
        raise AnswerSyntaxError(
            tok.column,
            "max_number",
            f"this product of numbers would exceed {MAX_NUMBER_BITS} bits (about 150 digits)",
        )
    if root and max(sizes, default=0) > MAX_ROOT_BITS:
        raise AnswerSyntaxError(
            tok.column,
            "max_number",
            f"a root of a number larger than {MAX_ROOT_BITS} bits (about 38 digits) is refused",
        )
    try:
        result = build(*operands)
    except TypeError:  # sympy comparing an undefined argument on construction: atan2(0, ln(0))
        raise AnswerSyntaxError(tok.column, "undefined", UNDEFINED) from None
    _check_number_size(result, tok.column)
    _check_combined_exponents(result, tok.column)
    return result


def _power(base: sp.Basic, exponent: sp.Basic, tok: Token) -> sp.Basic:
    """base^exponent, refused before sympy evaluates it if the exponent or the result is too large."""
    if exponent.is_Number:
        if abs(exponent) > MAX_EXPONENT:
            raise AnswerSyntaxError(
                tok.column, "max_exponent", f"a numeric exponent must be at most {MAX_EXPONENT} in size"
            )
        # sympy raises every number inside the base to the exponent ((10 q1)^3 = 1000 q1^3):
        # bound the size of what it would compute.
        p, q = int(exponent.p), int(exponent.q)
        bits = _number_bits(base)
        if bits * abs(p) > MAX_NUMBER_BITS:
            raise AnswerSyntaxError(tok.column, "max_number", "this power of a number is too large")
        if q != 1 and bits * abs(p) > MAX_ROOT_BITS:
            raise AnswerSyntaxError(
                tok.column,
                "max_number",
                f"a root of a number larger than {MAX_ROOT_BITS} bits (about 38 digits) is refused",
            )
        if base == 0 and exponent.is_negative:
            raise AnswerSyntaxError(tok.column, "division_by_zero", "division by zero")
    elif _number_bits(base) > MAX_ROOT_BITS or _number_bits(exponent) > MAX_ROOT_BITS:
        raise AnswerSyntaxError(tok.column, "max_number", "a symbolic power of a large number is refused")
    if base == 0 and not (exponent.is_Number and exponent.is_positive):
        raise AnswerSyntaxError(
            tok.column,
            "zero_power",
            "0 to a symbolic power is 0 only where the exponent is positive and undefined elsewhere: type 0",
        )
    return _built(sp.Pow, (base, exponent), tok)


def _check_combined_exponents(expr: sp.Basic, column: int) -> None:
    """Refuse powers whose merged numeric exponent is too large ((q1^64)^64 is q1^4096)."""
    for power in expr.atoms(sp.Pow):
        if power.exp.is_Number and abs(power.exp) > MAX_COMBINED_EXPONENT:
            raise AnswerSyntaxError(
                column,
                "max_exponent",
                f"the powers combine to an exponent of {power.exp}, more than {MAX_COMBINED_EXPONENT}",
            )


_GROWING = (sp.exp, sp.sinh, sp.cosh)


def _grows(node: sp.Basic) -> bool:
    """Whether node grows exponentially in its argument: exp, sinh, cosh, or a number to a power x(q)."""
    return isinstance(node, _GROWING) or (node.is_Pow and node.base.is_number and not node.exp.is_Number)


def check_growth(expr: sp.Basic) -> None:
    """Refuse towers (a growing function inside another's argument) and a growing function of a large
    constant (exp(10^30)); exp(-10^30*q2^2) is a function of q2, sampled like any other.

    One walk of the tree, before anything is evaluated; raises AnswerSyntaxError('max_growth').
    """

    def walk(node: sp.Basic) -> tuple[bool, float]:  # (has a growing function, largest |number|)
        grows, largest = False, float(abs(node)) if node.is_Rational else 0.0
        for arg in node.args:
            g, n = walk(arg)
            grows, largest = grows or g, max(largest, n)
        if _grows(node):
            if grows:
                raise AnswerSyntaxError(
                    1,
                    "max_growth",
                    "exp, sinh, cosh and powers of a number may not be nested (exp(exp(x)), 2^2^x): "
                    "their value outgrows any number that can be evaluated",
                )
            if largest > MAX_GROWTH_NUMBER and not node.free_symbols:
                raise AnswerSyntaxError(
                    1,
                    "max_growth",
                    f"a number inside exp, sinh, cosh or a power's exponent must be at most "
                    f"{MAX_GROWTH_NUMBER:g} in size when no name is (exp(1e4) already has 4343 digits)",
                )
            return True, largest
        return grows, largest

    walk(expr)


def derivative_sizes(expr: sp.Basic, x: sp.Symbol) -> tuple[int, int, int]:
    """Upper estimates of the tree sizes of expr, d expr/dx and d2 expr/dx2, read off expr's tree.

    The chain and product rules multiply sizes: 38 nested sines are 115 nodes whose second derivative
    has 31 000. This bounds that growth without differentiating (sympy's diff of it takes a second).
    """
    if not node_has(expr, x):
        return sum(1 for _ in sp.preorder_traversal(expr)), 1, 1
    if expr.is_Atom:
        return 1, 1, 1
    parts = [derivative_sizes(a, x) for a in expr.args]
    moving = [p for a, p in zip(expr.args, parts, strict=True) if node_has(a, x)]
    size = 1 + sum(p[0] for p in parts)
    first = sum(p[1] for p in moving)
    second = sum(p[2] for p in moving)
    if expr.is_Add:
        return size, 1 + first, 1 + second
    if expr.is_Mul:  # (uv)' = u'v + uv', (uv)'' = u''v + 2u'v' + uv''
        k = len(moving)
        return size, 1 + first + k * size, 1 + second + 2 * (k - 1) * first + k * k * size
    # f(u): f'(u) u' and f''(u) u'^2 + f'(u) u''; f' and f'' (1/(1+u^2), sec(u) tan(u)) are a few copies of u.
    return size, 4 * size + first, 10 * size + 2 * first + second


def node_has(expr: sp.Basic, x: sp.Symbol) -> bool:
    """Whether x occurs in expr (free_symbols, without building sets for every subtree)."""
    return x in expr.free_symbols


def parse(text: str, names: Mapping[str, sp.Basic]) -> sp.Basic:
    """The sympy expression of an answer text; raises AnswerSyntaxError naming the column and rule.

    `names` maps the allowed names to sympy values (any robot's l3, m4, q3, ...; the exam's are the
    checker's, app.check.vocabulary); pi, e and the functions come with every vocabulary.
    """
    return parse_exactly(text, vocabulary(names))


def parse_exactly(text: str, names: Mapping[str, sp.Basic]) -> sp.Basic:
    """`parse` with exactly the names given, constants included: a vocabulary where e is not Euler's
    number (a control law's tracking error) adds no pi and no e of its own."""
    if not isinstance(text, str):
        raise AnswerSyntaxError(1, "type", "the answer must be a string")
    expr = _Parser(tokenize(text), dict(names)).parse()
    check_growth(expr)
    # an AccumBounds is sympy's "somewhere in this interval", the value of a function at infinity: atan(ln(0))
    if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo) or expr.atoms(AccumBounds):
        raise AnswerSyntaxError(1, "undefined", UNDEFINED)
    return expr


GRAMMAR_RULES = [
    'expr     := term (("+" | "-") term)*',
    'term     := unary (("*" | "/") unary | implicit)*',
    "implicit := power   (a product written without *: 2q1, 2(q1+1), (q1+1)(q2-1), m2 q2)",
    'unary    := ("+" | "-") unary | power',
    'power    := atom (("^" | "**") unary | SUPERSCRIPT)?',
    'atom     := NUMBER | NAME | FUNCTION "(" expr ")" | "atan2(" expr "," expr ")" | "(" expr ")"',
    'NUMBER   := digits ["." digits] [("e" | "E") ["+" | "-"] digits]',
    'NAME     := the longest run of ASCII letters, digits and "_" that does not start with a digit',
]
FUNCTION_MEANINGS = {
    "sin": "sine",
    "cos": "cosine",
    "tan": "tangent",
    "sec": "secant, 1/cos",
    "csc": "cosecant, 1/sin",
    "cot": "cotangent, 1/tan",
    "atan": "arctangent (principal value)",
    "sinh": "hyperbolic sine",
    "cosh": "hyperbolic cosine",
    "tanh": "hyperbolic tangent",
    "sqrt": "principal square root",
    "exp": "exponential",
    "ln": "natural logarithm (principal value)",
    "abs": "absolute value |x|",
    "sign": "sign(x): 1 for x > 0, -1 for x < 0, 0 at 0",
    "atan2": "atan2(y, x): the angle of the point (x, y), in (-pi, pi]",
}
ACCEPTED_EXAMPLES = [
    "m2*q2^2 + I1",
    "m2*q2**2",
    "-q1^2",
    "2^3^2",
    "1e-4",
    "5.1e-2",
    "3E2",
    "2e-1",
    "2q1",
    "2(q1 + 1)",
    "(q1 + 1)(q2 - 1)",
    "cos(q1)(q2 + 1)",
    "m2 q2",
    "m2(l1 + q2)",
    "dc1",
    "q2²",
    "q2⁻¹",
    "3 − q1",
    "2×q1·q2",
    "2π",
    "e^q1",
    "ln(b)",
    "abs(q2)",
    "atan2(yE, xE)",
]
REFUSED_EXAMPLES = [
    "1/2q1",
    "q1^2q2",
    "q1 2",
    "m2q2",
    "log(b)",
    "sin q1",
    "sin^2(q1)",
    "0^q2",
    "√b",
    "E",
    "q1, q2",
    "M11 = m2",
    "(10^30)^40*(10^30)^40",
]


_SYMPY_SPELLING = {"log": "ln", "Abs": "abs", "E": "e"}


def plain(expr: sp.Basic) -> str:
    """An expression as text in this grammar, which parse() reads back (ln, abs, e where sympy prints log, Abs, E)."""
    printed = sp.sstr(expr)
    return re.sub(r"[A-Za-z_][A-Za-z0-9_]*", lambda m: _SYMPY_SPELLING.get(m.group(), m.group()), printed)


def grammar(symbols: Mapping[str, sp.Basic], shorthand: Mapping[str, sp.Basic]) -> dict:
    """What the parser accepts and refuses in a vocabulary of symbols and shorthand, each decision with
    examples read by the parser itself."""

    def read(example: str) -> dict:
        try:
            return {"answer": example, "read_as": plain(parse(example, {**symbols, **shorthand}))}
        except AnswerSyntaxError as exc:
            return {
                "answer": example,
                "column": exc.column,
                "rule": exc.rule,
                "message": exc.message.split("; allowed")[0],
            }

    return {
        "grammar": GRAMMAR_RULES,
        "precedence": [
            "^ and ** are the same power, right-associative: a^b^c = a^(b^c)",
            "unary minus binds looser than a power: -q1^2 = -(q1^2)",
            "* / and implicit products bind alike, left to right: 2q1/3 = (2*q1)/3",
        ],
        "numbers": (
            "decimals and scientific notation, read exactly: 0.5 = 1/2, .25 = 1/4, 1e-4 = 1/10000, 3E2 = 300; "
            f"at most {MAX_DIGITS} digits and powers of ten within 1e-{MAX_DECIMAL_EXPONENT}..1e{MAX_DECIMAL_EXPONENT}. "
            "A number takes the e only when digits follow: 2e-1 is 0.2 (type 2*e - 1 for that), 2e is 2*e"
        ),
        "names": {
            "symbols": list(symbols),
            "shorthand": {name: plain(expr) for name, expr in shorthand.items()},
            "constants": {"pi": "π = 3.14159...", "e": "Euler's number 2.71828..."},
            "rule": "a name is the longest run of letters, digits and _: dc1 is one name, never d*c1; "
            "m2q2 is an unknown name (type m2*q2 or m2 q2)",
        },
        "functions": FUNCTION_MEANINGS,
        "operators": ["+", "-", "*", "/", "^", "**", "(", ")", ", (only inside atan2)"],
        "implicit_multiplication": {
            "accepted": "a number, name or ) followed by a name or (: 2q1, 2(q1+1), (q1+1)(q2-1), "
            "cos(q1)(q2+1), m2 q2; a symbol is never a function, so m2(l1+q2) = m2*(l1+q2)",
            "refused": [
                "after a division's operand: 1/2q1 reads (1/2)*q1 or 1/(2*q1); type one of them",
                "after an exponent typed with ^: q1^2q2 reads q1^2*q2 or q1^(2*q2); type one of them "
                "(q1²q2 with a superscript is accepted: it reads one way)",
                "a number after anything: q1 2 (type q1*2 or q1^2)",
            ],
        },
        "unicode": {
            "read_as": {
                **{ch: ascii_ for ch, ascii_ in UNICODE_READ.items() if ch != "\u00a0"},
                "no-break space": " ",
                "superscripts ⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺": "an exponent: q2² = q2^2, q2⁻¹ = q2^-1",
            },
            "refused": UNICODE_HINTS,
        },
        "refused_names": REFUSED_NAMES,
        "limits": {
            "length": MAX_LENGTH,
            "depth": MAX_DEPTH,
            "nodes": MAX_NODES,
            "digits": MAX_DIGITS,
            "numeric_exponent": MAX_EXPONENT,
            "combined_exponent": MAX_COMBINED_EXPONENT,
            "number_bits": MAX_NUMBER_BITS,
            "root_number_bits": MAX_ROOT_BITS,
        },
        "examples": {
            "accepted": [read(x) for x in ACCEPTED_EXAMPLES],
            "refused": [read(x) for x in REFUSED_EXAMPLES],
        },
    }
