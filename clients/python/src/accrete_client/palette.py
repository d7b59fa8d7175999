"""The service's outcome-class colours (Okabe–Ito, as the dashboard and the SVG/PNG
figures draw them: ``accrete_output::outcome_map::PALETTE``, served in
``/api/v1/vocabulary`` (``Client.vocabulary()``); a test checks the two agree). A copy, so
that plots can be coloured without a server."""

from __future__ import annotations

from typing import Dict

# Palette keys: the classes by the names the server writes, then the states of a point.
PALETTE: Dict[str, str] = {
    "sticking": "#0072b2",
    "at_rest_without_sticking": "#009e73",
    "bouncing": "#e69f00",
    "fragmentation": "#d55e00",
    "not_a_collision": "#999999",
    "unresolved": "#c4c4c4",
    "unsettled": "#f0e442",
    "failed": "#000000",
    "pending": "#ebebeb",
}

# Colours of classes the palette does not know, by the sum of the name's bytes.
FALLBACK = ("#56b4e9", "#cc79a7")


def class_colour(cls: str) -> str:
    """The colour of an outcome class (or of ``failed``/``pending``), as the service draws it."""
    if cls in PALETTE:
        return PALETTE[cls]
    return FALLBACK[sum(cls.encode()) % len(FALLBACK)]


# The study's classes by the names the server writes.
CLASS_COLOURS: Dict[str, str] = {
    c: class_colour(c)
    for c in ("sticking", "at_rest_without_sticking", "bouncing", "fragmentation", "not_a_collision", "unresolved")
}
