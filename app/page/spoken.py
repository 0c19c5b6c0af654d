"""Plain-text renditions of formulas: MathML's alttext and the names screen readers announce."""

import html
import re

from app import steps

# TeX commands read as words or characters (the rest lose their backslash).
WORDS = {
    r"\dot": "dot ",
    r"\ddot": "ddot ",
    r"\bar": "bar ",
    r"\det": "det ",
    r"\max": "max",
    r"\left": "",
    r"\right": "",
    r"\quad": " ",
    r"\,": " ",
    r"\cdot": " · ",
    r"\le": " ≤ ",
    r"\ge": " ≥ ",
    r"\in": " ∈ ",
    r"\tau": "τ",
    r"\pi": "π",
    r"\theta": "θ",
    r"\omega": "ω",
    r"\infty": "∞",
    r"\int": "∫",
    r"\sum": "Σ",
    r"\to": " → ",
    r"\ne": " ≠ ",
    r"\approx": " ≈ ",
    r"\dagger": "†",
    r"\top": "T",
}


def spoken(latex: str) -> str:
    """A TeX formula as short plain text: '\\dot{q}^{*}_{1}' -> 'dot q^*_1'."""
    text = latex.replace("\\\\", "; ").replace("&", " ")
    text = re.sub(r"\\(begin|end)\{[a-z]*\}", "", text)
    previous = None
    while previous != text:  # innermost first: \frac{a}{b} -> (a)/(b), \sqrt{x} -> sqrt(x)
        previous = text
        text = re.sub(r"\\frac\{([^{}]*)\}\{([^{}]*)\}", r"(\1)/(\2)", text)
        text = re.sub(r"\\sqrt\{([^{}]*)\}", r"sqrt(\1)", text)
        text = re.sub(r"([_^])\{([^{}]*)\}", r"\1\2", text)
        text = re.sub(r"\\(dot|ddot|bar|hat|tilde)\{([^{}]*)\}", r"\\\1 \2", text)
        text = re.sub(r"\\(mathrm|text|mathbf|operatorname)\{([^{}]*)\}", r"\2", text)
    for command in sorted(WORDS, key=len, reverse=True):
        text = re.sub(re.escape(command) + r"(?![A-Za-z])", lambda _m, c=command: WORDS[c], text)
    text = re.sub(r"\\([A-Za-z]+)", r"\1", text)
    text = re.sub(r"[{}]", "", text)
    return re.sub(r"\s+", " ", text).strip()


def with_alttext(markup: str, text: str) -> str:
    """MathML with an alttext on its <math> element (assistive technology and copy-paste)."""
    return markup.replace("<math ", f'<math alttext="{html.escape(text, quote=True)}" ', 1)


def mathml(latex: str, display: str = "block", text: str | None = None) -> str:
    """MathML of a TeX formula with its plain-text rendition as alttext."""
    return with_alttext(steps.mathml(latex, display), text if text is not None else spoken(latex))
