"""The service's outcome-class colours (Okabe–Ito, as the dashboard and the SVG/PNG
figures draw them: ``accrete_output::outcome_map::PALETTE``, served as ``/ui/palette.js``;
a test checks the two agree)."""

from __future__ import annotations

from typing import Dict

# Palette keys: a class name matches a key that it equals, starts with or ends with
# (``at_rest_without_sticking`` is ``at_rest``).
PALETTE: Dict[str, str] = {
    "sticking": "#0072b2",
    "at_rest": "#009e73",
    "bouncing": "#e69f00",
    "mass_transfer": "#56b4e9",
    "fragmentation": "#d55e00",
    "erosion": "#cc79a7",
    "not_a_collision": "#999999",
    "unresolved": "#c4c4c4",
    "unsettled": "#f0e442",
    "failed": "#000000",
    "pending": "#ebebeb",
}


def class_colour(cls: str, default: str = "#969696") -> str:
    """The colour of an outcome class (or of ``failed``/``pending``), as the service draws it."""
    if cls in PALETTE:
        return PALETTE[cls]
    # Prefixes before suffixes, as the service matches (`at_rest_without_sticking`).
    for key, colour in PALETTE.items():
        if cls.startswith(key + "_"):
            return colour
    for key, colour in PALETTE.items():
        if cls.endswith("_" + key):
            return colour
    return default


# The study's classes by the names the server writes.
CLASS_COLOURS: Dict[str, str] = {
    c: class_colour(c)
    for c in ("sticking", "at_rest_without_sticking", "bouncing", "fragmentation", "not_a_collision", "unresolved")
}
