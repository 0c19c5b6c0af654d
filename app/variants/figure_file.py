"""The variant's robot figure as a file that travels with an exported question (Moodle, PrairieLearn).

The page's figure (drawn from the robot's own kinematics with the variant's numbers) needs the site's
stylesheet; a file in an LMS has none, so the figure's rules go inside the SVG, and the variant's
numbers are printed under the drawing.
"""

import base64
import re
from functools import cache
from html import escape

import numpy as np

from app import ROOT, robots
from app.robot_figure import drawing_pose, robot_figure
from app.variants import families as fam
from app.variants.variant import Variant, robot_description

LINE = 26  # px: one line of the numbers under the drawing, in the figure's units


def figure_pose(v: Variant, d: robots.Description) -> tuple[np.ndarray, str]:
    """The configuration the statement fixes, where it fixes one (q̄; the resting joints at k), and its words."""
    q = drawing_pose(d)
    if v.template == "ex4":
        bars = [v.values[s.name] for s in fam.holding_configuration(fam.model(v.robot))]
        return np.array([float(b) for b in bars]), "at the configuration q̄ it is held in"
    if v.template == "ex5":
        q[1:] = float(v.values[fam.k.name])
        return q, "with the resting joints at k"
    return q, "in a sample configuration"


@cache
def style() -> str:
    """The site's rules for figures (svg.figure ...), with its colour variables resolved."""
    css = (ROOT / "static" / "page.css").read_text()
    rules = [
        line.strip()
        for line in css.splitlines()
        if line.startswith("svg.figure .") or line.startswith("svg.figure text")
    ]
    return "\n".join(rules).replace("var(--ink)", "#1b1b1f")


def name(v: Variant, numbers: bool = True) -> str:
    """The figure's file name: one per variant, or one per family for its shape alone."""
    return f"rplab_{v.template}_{v.seed}.svg" if numbers else f"rplab_{v.template}_{v.robot}_shape.svg"


def svg(v: Variant, numbers: bool = True) -> str:
    """A standalone SVG: the variant's robot at the configuration the statement fixes, its numbers below
    (without `numbers`, the shape alone, for a question whose numbers are drawn elsewhere)."""
    d = robots.robot(robot_description(v))
    q, _ = figure_pose(v, d)
    drawing = robot_figure(d, fam.model(v.robot), f"rplab-{v.template}-{v.seed}", q)
    x0, y0, w, h = (float(x) for x in re.search(r'viewBox="([^"]+)"', drawing)[1].split())
    data = v.data.split(". ", 1)[-1].rstrip(".").split("; ") if numbers else []
    lines = [", ".join(data[i : i + 4]) for i in range(0, len(data), 4)]
    height = h + LINE * (len(lines) + 0.5)
    width = max([w, *(len(s) * 9.5 for s in lines)])
    text = "".join(
        f'<text x="{x0:.0f}" y="{y0 + h + LINE * (j + 1):.0f}" style="font-size:17px">{escape(s)}</text>'
        for j, s in enumerate(lines)
    )
    head, _, rest = drawing.partition(">")
    head = re.sub(r'viewBox="[^"]+"', f'viewBox="{x0:.0f} {y0:.0f} {width:.0f} {height:.0f}"', head)
    head += f' width="{width:.0f}" height="{height:.0f}"'
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        + head
        + f"><style>{style()}</style>"
        + rest.removesuffix("</svg>")
        + text
        + "</svg>\n"
    )


def figure_html(v: Variant, numbers: bool = True) -> str:
    """The variant's figure in a question's text: Moodle serves @@PLUGINFILE@@ from the file beside the text."""
    alt = (
        f"The {v.robot} robot of this variant, drawn with its numbers" if numbers else f"The {v.robot} robot"
    )
    return f'<p><img src="@@PLUGINFILE@@/{name(v, numbers)}" alt="{escape(alt)}" width="480"></p>'


def figure_element(v: Variant, numbers: bool = True) -> str:
    """The figure as Moodle XML carries a question's files: base64 inside the text's element."""
    data = base64.b64encode(svg(v, numbers).encode()).decode()
    return f'      <file name="{name(v, numbers)}" path="/" encoding="base64">{data}</file>\n'
