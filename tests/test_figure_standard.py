"""The figure standard (``FigureProblems``), which the suite applies to every figure a test saves (conftest): each
rule catches the fault it names, and a figure that meets them all passes."""

import matplotlib.pyplot as plt
import numpy as np

from basesense.diagrams.analysis.plots import FigureProblems


def _good():
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True)
    t = np.linspace(0, 1, 50)
    a1.plot(t, np.sin(t), label="f_z")
    for s in (-1, 1):  # two limit lines drawn alike: one legend entry names both
        a1.axhline(1.2 * s, ls=":", c="k", label="limit" if s > 0 else "_")
    a1.legend()
    a1.set_ylabel("force [N]")
    a1.set_title("a test figure")
    a2.plot(t, t, label="z")
    a2.set_ylabel("height [m]")
    a2.set_xlabel("time [s]")  # the top panel shares it
    return fig, a1, a2


def test_a_figure_that_meets_the_standard_passes():
    fig, _, _ = _good()
    assert FigureProblems(fig) == []
    fig, ax = plt.subplots()
    ax.bar([0, 1], [2.0, 3.0])
    ax.set_xticks([0, 1], ["sh. pitch", "elbow"])  # a categorical axis needs no unit
    ax.set_xlabel("joint")
    ax.set_ylabel("σ [N·m]")
    ax.set_title("bars")
    assert FigureProblems(fig) == []


def test_each_rule_names_its_fault():
    fig, a1, a2 = _good()
    a1.set_title("")
    assert FigureProblems(fig) == ["no title"]
    fig, a1, a2 = _good()
    a2.set_ylabel("height")
    assert FigureProblems(fig) == ["panel 2: y label 'height' has no [unit]"]
    fig, a1, a2 = _good()
    a2.set_xlabel("")
    assert FigureProblems(fig) == ["panel 1 (a test figure): no x label", "panel 2: no x label"]
    fig, a1, a2 = _good()
    a1.plot([0, 1], [0, 0.5], "r--")  # drawn unlike any named line
    assert FigureProblems(fig) == ["panel 1 (a test figure): 1 of 4 lines or marker sets have no legend entry"]
    fig, a1, a2 = _good()
    a2.plot([0, 1], [1, 0], label="z2")
    assert FigureProblems(fig) == ["panel 2: no legend"]
    fig, a1, a2 = _good()
    a1.set_ylim(-100, 100)  # 1.2 N of data on a ±100 N axis
    assert FigureProblems(fig) == ["panel 1 (a test figure): the data span 0 to 1.2 of a y axis from -100 to 100"]
