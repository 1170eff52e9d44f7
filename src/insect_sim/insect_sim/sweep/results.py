"""The result files of a sweep: the table (CSV, one row per point, grid order) and the JSON
document (the same rows with each point's modes and identification detail).

Floats are written with ``repr`` (the shortest text that reads back to the same double), so a
table read back with :func:`read_table` holds exactly the numbers the workers computed. An empty
cell is a value the point does not have (a failed point's results, a fourth mode that does not
exist); non-finite numbers are written as empty cells in the CSV and ``null`` in the JSON.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any, Iterable

TABLE_NAME = "sweep.csv"
JSON_NAME = "sweep.json"
#: columns that hold text or flags; every other column is a number
_TEXT_COLUMNS = {"key", "error", "insect"}
_BOOL_COLUMNS = {"ok", "stable"}
_INT_COLUMNS = {"index"}


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def write_table(path: Path, rows: Iterable[dict], columns: list[str]) -> Path:
    """CSV with a header of ``columns``; a column a row lacks is an empty cell."""
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row.get(c)) for c in columns])
    return path


def _parse(column: str, text: str) -> Any:
    if text == "":
        return None
    if column in _TEXT_COLUMNS or column.endswith("_kind"):
        return text
    if column in _BOOL_COLUMNS:
        return text == "true"
    if column in _INT_COLUMNS:
        return int(text)
    return float(text)


def read_table(path: Path) -> list[dict]:
    """The rows of a table written by :func:`write_table`, typed as they were written."""
    with open(path, newline="", encoding="utf-8") as handle:
        return [{c: _parse(c, v) for c, v in row.items()} for row in csv.DictReader(handle)]


def json_safe(value: Any) -> Any:
    """``value`` with non-finite floats replaced by None (JSON has no nan or inf)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def write_json(path: Path, document: dict) -> Path:
    path.write_text(json.dumps(json_safe(document), indent=1, allow_nan=False) + "\n",
                    encoding="utf-8")
    return path


def read_json(path: Path) -> dict:
    return json.loads(Path(path).read_text(encoding="utf-8"))
