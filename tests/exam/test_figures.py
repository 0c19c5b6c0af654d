"""Figs. 1-2 as typeset: every label clear of every arrow, of the robot's links and of the other labels.

The boxes come from the SVG alone: a label's box from its anchor, its font sizes (static/page.css:
22 px text, 15 px subscripts, shifted down) and its character count at a generous 0.62 em per
character; an arrow is its line plus its arrowhead (the SVG marker: a triangle 7 stroke widths long and
wide), a link its stroked line.
"""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
import shapely

from app.exercises import ex4
from app.exercises import rp as robot_module
from app.exercises.rp import DEFAULT_ROBOT
from app.exercises.trajectory import DEFAULT_TRAJECTORY, Trajectory
from app.figures import exercise_figure, figure1, figure2

SVG = "{http://www.w3.org/2000/svg}"
TEXT_PX, SUB_PX = 22.0, 15.0  # static/page.css: svg.figure text, svg.figure .sub
EM_PER_CHAR = 0.62  # DejaVu Serif's widest common glyphs are ~0.6 em: the estimate errs large
SUB_DROP = 0.3 * TEXT_PX  # baseline-shift="sub" lowers a subscript by about this
CLEARANCE = 2.0  # px of white between a label and anything else
# Stroke widths (px) of the lines a label must keep clear of (static/page.css).
STROKES = {"axis": 2, "dim": 1.5, "gravity": 3, "force": 3.5, "link": 14, "slider": 10, "guide": 26}
MARKER = 7  # markerWidth = markerHeight = 7 (stroke widths)


def label_boxes(svg: str) -> list[tuple[str, tuple[float, float, float, float]]]:
    """(text, (x0, y0, x1, y1)) of every <text>, from its anchor, its runs' sizes and lengths."""
    boxes = []
    for text in ET.fromstring(svg).iter(f"{SVG}text"):
        x, y = float(text.get("x")), float(text.get("y"))
        width, top, bottom = 0.0, y - TEXT_PX / 2, y + TEXT_PX / 2
        runs = [(text.text or "", TEXT_PX, 0.0)]
        for span in text:
            sub = "sub" in (span.get("class") or "")
            runs.append((span.text or "", SUB_PX if sub else TEXT_PX, SUB_DROP if sub else 0.0))
            runs.append((span.tail or "", TEXT_PX, 0.0))
        for chars, size, drop in runs:
            width += len(chars) * EM_PER_CHAR * size
            if chars:
                bottom = max(bottom, y + drop + size / 2)
        anchor = text.get("text-anchor", "start")
        x0 = {"start": x, "middle": x - width / 2, "end": x - width}[anchor]
        content = "".join(t for t in text.itertext())
        boxes.append((content, (x0, top, x0 + width, bottom)))
    return boxes


def strokes(svg: str) -> list[tuple[str, np.ndarray, np.ndarray, float]]:
    """(class, start, end, half width) of each arrow, arrowhead and link the labels must avoid."""
    out = []
    for line in ET.fromstring(svg).iter(f"{SVG}line"):
        kind = next((k for k in (line.get("class") or "").split() if k in STROKES), None)
        if kind is None or "ghost" in (line.get("class") or ""):
            continue
        a = np.array([float(line.get("x1")), float(line.get("y1"))])
        b = np.array([float(line.get("x2")), float(line.get("y2"))])
        width = STROKES[kind]
        out.append((kind, a, b, width / 2))
        if line.get("marker-end") and np.linalg.norm(b - a) > 0:
            # The marker's triangle: its tip 0.1 of its length beyond the line's end (refX = 9 of 10).
            head = MARKER * width
            along = (b - a) / np.linalg.norm(b - a)
            tip = b + 0.1 * head * along
            back, normal = tip - head * along, np.array([-along[1], along[0]])
            left, right = back + head / 2 * normal, back - head / 2 * normal
            out += [(kind + " head", e0, e1, 0.5) for e0, e1 in ((tip, left), (left, right), (right, tip))]
    return out


def segment_box_distance(a: np.ndarray, b: np.ndarray, box) -> float:
    """0 if the segment a-b crosses the box, else the shortest distance between them (by shapely,
    so the check does not share the clipping the figures place their labels with)."""
    return shapely.LineString([a, b]).distance(shapely.box(*box))


def boxes_overlap(p, q, margin: float) -> bool:
    return not (
        p[2] + margin <= q[0] or q[2] + margin <= p[0] or p[3] + margin <= q[1] or q[3] + margin <= p[1]
    )


def collisions(svg: str) -> list[str]:
    """Every label touching an arrow, a link or another label, in words."""
    labels, lines = label_boxes(svg), strokes(svg)
    found = []
    for i, (text, box) in enumerate(labels):
        for kind, a, b, half in lines:
            gap = segment_box_distance(a, b, box) - half
            if gap < CLEARANCE:
                found.append(f"{text!r} on the {kind} ({gap:.1f} px)")
        for other, box2 in labels[i + 1 :]:
            if boxes_overlap(box, box2, CLEARANCE):
                found.append(f"{text!r} touches {other!r}")
    return found


def test_the_collision_check_sees_a_label_on_an_arrow():
    """The check can fail: a label put on Fig. 2's force arrow, and two labels on each other."""
    svg = figure2()
    on_arrow = svg.replace("</svg>", '<text x="30" y="0" text-anchor="middle">arrow</text></svg>')
    assert any("'arrow' on the axis" in c for c in collisions(on_arrow))
    twice = svg.replace("</svg>", '<text x="-200" y="-300">ab</text><text x="-190" y="-295">cd</text></svg>')
    assert "'ab' touches 'cd'" in collisions(twice)


@pytest.mark.parametrize("exercise", [1, 2, 3, 4, 5])
def test_exam_figures_have_their_labels_clear(exercise):
    svg, _caption = exercise_figure(exercise)
    assert collisions(svg) == []


# Other proportions and motions, as the variant pages draw them.
ROBOTS = [
    DEFAULT_ROBOT,
    robot_module.Robot(l1=0.8, l2=0.2, dc1=0.3),
    robot_module.Robot(l1=0.35, l2=0.3, dc1=0.2),
]


@pytest.mark.parametrize("robot", ROBOTS, ids=["default", "long-l1", "short-l1"])
def test_figures_of_other_robots_have_their_labels_clear(robot):
    assert collisions(figure1(robot, ident="a")) == []
    assert collisions(figure1(robot, ident="b", trajectory=Trajectory(0.1, 0.9, 0.5, 2.0))) == []
    assert collisions(figure1(robot, ident="c", gravity=False, trajectory=DEFAULT_TRAJECTORY)) == []
    for task in (ex4.Task(), ex4.Task(xE=0.6, yE=-0.35)):
        try:
            svg = figure2(robot, task, ident="d")
        except ValueError:
            continue  # the contact point out of this robot's reach
        assert collisions(svg) == []
