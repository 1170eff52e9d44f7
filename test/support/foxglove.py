"""The Foxglove layout (tools/foxglove) read as the tests check it against recorded bags."""

from __future__ import annotations

import json
import re
from pathlib import Path

LAYOUT = Path(__file__).resolve().parents[2] / "tools" / "foxglove" / "insect_hover.layout.json"


def layout() -> dict:
    return json.loads(LAYOUT.read_text())


def plot_paths(panels: dict) -> list[str]:
    """Every message path of the layout's plot panels."""
    return [p["value"] for key, cfg in panels.items() if key.startswith("Plot!") for p in cfg["paths"]]


def resolve(message, path: str) -> list:
    """The values of a Foxglove message path after the topic (``.a.b``, ``[i]``, ``[:]``,
    ``{field=="text"}`` filters) on a decoded message; raises AttributeError/IndexError if a
    field does not exist."""
    values = [message]
    for token in re.findall(r'\.\w+|\[\d*:?\d*\]|\{\w+=="[^"]*"\}', path):
        if token.startswith("."):
            values = [getattr(v, token[1:]) for v in values]
        elif token.startswith("{"):
            field, text = re.match(r'\{(\w+)=="([^"]*)"\}', token).groups()
            values = [v for v in values if getattr(v, field) == text]
        elif token == "[:]":
            values = [item for v in values for item in v]
        else:
            values = [v[int(token[1:-1])] for v in values]
    return values
