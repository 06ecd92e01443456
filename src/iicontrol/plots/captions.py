"""Which thesis figure each written figure reproduces, and the caption that says so.

:data:`THESIS_FIGURES` maps a shipped scenario and a figure stem to the thesis figure of
each variant: in the thesis every controller has its own figure (I&I in Fig. 5.2,
backstepping in Fig. 5.3), here the variants of a scenario share one figure, so the
comparison figure reproduces both. Figures the thesis does not have (the position-error
norm, the rotor forces) have no entry and say so.
"""

from __future__ import annotations

from collections.abc import Iterable

_CH5_NOMINAL = {
    "path_3d": {"ii": "5.2", "backstepping": "5.3"},
    "euler_angles": {"ii": "5.4", "backstepping": "5.5"},
    "path_xy": {"ii": "5.6", "backstepping": "5.7"},
    "control_inputs": {"ii": "5.8", "backstepping": "5.9"},
}
_CH8 = ("H", "H_err", "Psi", "F_pad", "estimates")


def _drilling(variant: str, number: str) -> dict[str, dict[str, str]]:
    return {stem: {variant: number} for stem in _CH8}


THESIS_FIGURES: dict[str, dict[str, dict[str, str]]] = {
    "ch5-nominal": _CH5_NOMINAL,
    "ch5-uncertain-below": {
        "path_3d": {"ii": "5.10", "backstepping": "5.11"},
        "path_yz": {"ii": "5.12", "backstepping": "5.13"},
        "euler_angles": {"ii": "5.14", "backstepping": "5.15"},
        "control_inputs": {"ii": "5.16", "backstepping": "5.17"},
    },
    "ch5-uncertain-above": {"path_3d": {"ii": "5.18", "backstepping": "5.19"}},
    "ch6-observers": {
        "path_3d": {"ii-observer": "6.2", "luenberger": "6.3"},
        "estimation_error": {"ii-observer": "6.4", "luenberger": "6.5"},
        "euler_angles": {"ii-observer": "6.6", "luenberger": "6.7"},
    },
    "ch7-adaptive": {
        "path_3d": {"ii-adaptive": "7.3", "l1-adaptive": "7.8"},
        "path_xy": {"ii-adaptive": "7.4", "l1-adaptive": "7.9"},
        "euler_angles": {"ii-adaptive": "7.5", "l1-adaptive": "7.10"},
        "control_inputs": {"ii-adaptive": "7.6", "l1-adaptive": "7.11"},
        "parameter_estimates": {"ii-adaptive": "7.7", "l1-adaptive": "7.12"},
    },
    "ch8-ii-case1": _drilling("ii-adaptive", "8.2"),
    "ch8-ii-case2": _drilling("ii-adaptive", "8.3"),
    "ch8-ii-case3": _drilling("ii-adaptive", "8.4"),
    "ch8-l1-nominal": _drilling("l1-adaptive", "8.5"),
    "ch8-l1-case1": _drilling("l1-adaptive", "8.6"),
    "ch8-l1-case2": _drilling("l1-adaptive", "8.7"),
    "ch8-l1-case3": _drilling("l1-adaptive", "8.8"),
}
"""Scenario -> figure stem -> variant -> thesis figure number."""


def thesis_figures(scenario: str | None, stem: str, variants: Iterable[str] | None = None) -> list[str]:
    """Thesis figure numbers that figure ``stem`` of ``scenario`` reproduces, in thesis order.

    Args:
        scenario: Scenario name (None: unknown, no figure).
        stem: Figure file stem (``path_3d``).
        variants: The variants drawn on it (None: every variant the thesis shows).

    Returns:
        Figure numbers such as ``["5.2", "5.3"]``; empty when the thesis has no such figure.

    """
    by_variant = THESIS_FIGURES.get(scenario or "", {}).get(stem, {})
    chosen = by_variant.values() if variants is None else [by_variant[v] for v in variants if v in by_variant]
    return sorted(set(chosen), key=lambda n: tuple(int(part) for part in n.split(".")))


def figure_reference(numbers: list[str]) -> str:
    """``"thesis Fig. 5.2"``, ``"thesis Figs 5.2, 5.3"`` or ``""`` for no number."""
    if not numbers:
        return ""
    return f"thesis Fig. {numbers[0]}" if len(numbers) == 1 else f"thesis Figs {', '.join(numbers)}"


def caption(scenario: str | None, stem: str, title: str, variants: Iterable[str] | None = None) -> str:
    """Caption of a figure: ``"<title> (thesis Figs 5.2, 5.3)"``, or ``"<title> (not in the thesis)"``.

    Args:
        scenario: Scenario name.
        stem: Figure file stem.
        title: What the figure shows (``"ch5-nominal: 3D path"``).
        variants: The variants drawn on it (None: all).

    """
    reference = figure_reference(thesis_figures(scenario, stem, variants))
    if reference:
        return f"{title} ({reference})"
    known = scenario in THESIS_FIGURES
    return f"{title} (not in the thesis)" if known else title
