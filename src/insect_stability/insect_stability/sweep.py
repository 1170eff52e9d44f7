"""Parameter sweeps of the hover analysis: the grid, the insect at a grid point, and what one
point computes (pure: no scheduler, no I/O beyond reading the base insect file).

A sweep varies fields of an insect parameter file (the YAML names of
:mod:`insect_aero.insects`, e.g. ``wingbeat_frequency_hz``, ``stroke_amplitude_deg``,
``wing_mass_fraction``) and the pseudo-field :data:`ISOMETRIC_SCALE` (body size). Each
``FIELD=LO:HI:N`` gives N evenly spaced values from LO to HI inclusive; several fields give their
Cartesian product, the first field varying slowest.

A point is the base file's mapping with the point's values written into it, validated by
:func:`insect_aero.insects.insect_from_mapping`, the same validation as a file: an implausible
point fails with the field and the reason. :func:`analyse_point` then runs the pipeline of
:func:`insect_stability.analysis.analyse_insect` (trim, derivatives, eigenmodes) and returns a
flat row; a point that fails raises :class:`SweepPointError` with its key and reason, so a
scheduler reports it and goes on with the others.
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from insect_aero.insects import (InsectParameterError, InsectParams, insect_from_mapping,
                                 read_insect_file)

from .analysis import analyse_insect
from .derivatives import DERIVATIVE_NAMES
from .linear_model import eigen_to_json

#: Body size: multiplies the lengths (wing length, mean chord; the body length follows through
#: body_length_over_R) by s, the mass by s^3 and the pitch inertia by s^5, at the same wingbeat
#: frequency, stroke amplitude and angles (isometric scaling, geometric similarity; Ellington
#: 1984a, Phil Trans R Soc B 305:1-15, discusses how real insects depart from it). Applied to the
#: base file before any other varied field, so ``mass_mg`` given too overrides the scaled mass.
ISOMETRIC_SCALE = "isometric_scale"
#: (table1 field, exponent of s) of :data:`ISOMETRIC_SCALE`
_ISOMETRIC_EXPONENTS = (("wing_length_mm", 1), ("mean_chord_mm", 1), ("mass_mg", 3),
                        ("pitch_inertia_kg_m2", 5))
#: largest number of points of one sweep (the product of the N's): a typing slip should not
#: queue a million tasks
MAX_POINTS = 100_000
#: eigen columns of a row: the modes in the paper's numbering (§3.2), at most four
MAX_MODES = 4


class SweepError(ValueError):
    """A bad sweep specification (``--vary`` text, field, range); the message is one line."""


class SweepPointError(RuntimeError):
    """One grid point failed (implausible parameters, no trim, an identification that failed).

    ``str(error)`` is one line, ``"<key> (<field>=<value>, ...): <reason>"``.
    """

    @classmethod
    def at(cls, point: "SweepPoint", reason: object) -> "SweepPointError":
        where = f"{point.key} ({point.describe()})" if point.values else point.key
        return cls(f"{where}: {' '.join(str(reason).split())}")


@dataclass(frozen=True)
class Vary:
    """One varied field: N values from ``low`` to ``high`` inclusive (N = 1: ``low`` only)."""

    field: str
    low: float
    high: float
    count: int

    @property
    def values(self) -> tuple[float, ...]:
        if self.count == 1:
            return (self.low,)
        step = (self.high - self.low) / (self.count - 1)
        # the last value is HI exactly, not LO + (N-1) step with its round-off
        return tuple(self.low + k * step for k in range(self.count - 1)) + (self.high,)


@dataclass(frozen=True)
class SweepPoint:
    """One grid point: its key (``p000``, ``p001``, ...; grid order) and the varied values."""

    index: int
    key: str
    values: tuple[tuple[str, float], ...]    # (field, value) in the order of the --vary options

    def describe(self) -> str:
        return ", ".join(f"{f}={v:.6g}" for f, v in self.values)


@dataclass(frozen=True)
class BaseInsect:
    """The insect a sweep starts from: its validated parameters, the file's mapping (the fields
    are written into a copy of it) and where it came from."""

    params: InsectParams
    mapping: Mapping[str, Any]
    origin: str


def variable_fields(base: BaseInsect) -> tuple[str, ...]:
    """Every field a sweep may vary: the numeric fields of the (validated, so complete) file,
    table1 then model, and the body size scale."""
    return tuple(base.mapping["table1"]) + tuple(base.mapping["model"]) + (ISOMETRIC_SCALE,)


def load_base(name_or_path: str | Path) -> BaseInsect:
    """The base insect (built-in name or YAML path), read and validated as ``load_insect`` does.

    Raises :class:`insect_aero.insects.InsectParameterError` naming the file and the reason.
    """
    mapping, origin = read_insect_file(name_or_path)
    return BaseInsect(insect_from_mapping(mapping, origin=origin), mapping, origin)


def parse_vary(text: str, fields: tuple[str, ...]) -> Vary:
    """``FIELD=LO:HI:N`` -> :class:`Vary`, ``FIELD`` one of ``fields``
    (:func:`variable_fields`); raises :class:`SweepError` with the reason."""
    field, sep, spec = text.partition("=")
    field = field.strip()
    if not sep or not field:
        raise SweepError(f"--vary {text!r}: expected FIELD=LO:HI:N, e.g. wingbeat_frequency_hz=140:180:5")
    if field not in fields:
        raise SweepError(f"--vary {text!r}: unknown field {field!r} (known: {', '.join(fields)})")
    parts = spec.split(":")
    if len(parts) != 3:
        raise SweepError(f"--vary {text!r}: expected LO:HI:N after '=', got {spec!r}")
    bounds = []
    for name, raw in zip(("LO", "HI"), parts[:2]):
        try:
            value = float(raw)
        except ValueError:
            raise SweepError(f"--vary {text!r}: {name} {raw!r} is not a number") from None
        if not math.isfinite(value):
            raise SweepError(f"--vary {text!r}: {name} must be finite, got {raw!r}")
        bounds.append(value)
    try:
        count = int(parts[2])
    except ValueError:
        raise SweepError(f"--vary {text!r}: N {parts[2]!r} is not a whole number") from None
    if count < 1:
        raise SweepError(f"--vary {text!r}: N must be at least 1, got {count}")
    low, high = bounds
    if low > high:
        raise SweepError(f"--vary {text!r}: LO {low:g} is above HI {high:g}")
    if count > 1 and low == high:
        raise SweepError(f"--vary {text!r}: LO equals HI, so N must be 1, got {count}")
    return Vary(field, low, high, count)


def make_grid(varies: list[Vary] | tuple[Vary, ...]) -> list[SweepPoint]:
    """The Cartesian product of the varied fields (the first varies slowest)."""
    if not varies:
        raise SweepError("give at least one --vary FIELD=LO:HI:N")
    fields = [v.field for v in varies]
    duplicates = sorted({f for f in fields if fields.count(f) > 1})
    if duplicates:
        raise SweepError(f"--vary: field {duplicates[0]!r} is given more than once")
    total = math.prod(v.count for v in varies)
    if total > MAX_POINTS:
        raise SweepError(f"--vary: {total} points is more than the limit of {MAX_POINTS}")
    width = max(3, len(str(total - 1)))
    return [SweepPoint(k, f"p{k:0{width}d}", tuple(zip(fields, combo)))
            for k, combo in enumerate(itertools.product(*(v.values for v in varies)))]


def point_mapping(base: Mapping[str, Any], values) -> dict:
    """A copy of the file mapping ``base`` with the point's ``(field, value)`` pairs written in
    (model fields into their ``value``; :data:`ISOMETRIC_SCALE` first)."""
    data = copy.deepcopy(dict(base))
    table1 = data["table1"]
    model = data["model"]
    values = dict(values)
    if ISOMETRIC_SCALE in values:
        s = values.pop(ISOMETRIC_SCALE)
        if not (isinstance(s, float) and s > 0.0):
            raise InsectParameterError(f"{ISOMETRIC_SCALE}: must be a positive number, got {s!r}")
        for key, exponent in _ISOMETRIC_EXPONENTS:
            table1[key] = table1[key] * s ** exponent
    for key, value in values.items():
        if key in table1:
            table1[key] = value
        elif key in model:
            model[key] = dict(model[key], value=value)
        else:
            raise InsectParameterError(f"unknown field {key!r}")
    return data


def insect_at(base: BaseInsect, point: SweepPoint) -> InsectParams:
    """The validated insect of a grid point (raises ``InsectParameterError`` naming the field)."""
    return insect_from_mapping(point_mapping(base.mapping, point.values),
                               origin=Path(base.origin).name)


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def analysis_row(point: SweepPoint, analysis) -> dict:
    """The flat row of one analysed point: its values, the trim, the nine derivatives, each mode
    (kind and eigenvalue in units of n, the paper's numbering) and the §3.3.1 rigid-body check."""
    row: dict[str, Any] = {"key": point.key, "index": point.index}
    row.update(dict(point.values))
    t = analysis.trim
    row.update({"ok": True, "error": None,
                "trim_alpha_d_deg": t.alpha_down_deg, "trim_alpha_u_deg": t.alpha_up_deg,
                "trim_mean_stroke_deg": t.mean_stroke_deg,
                "weight_coefficient": analysis.scales.weight_coefficient})
    row.update({f"{name}_nd": value for name, value in analysis.derivatives.as_dict().items()})
    eigen = analysis.eigen
    for k in range(1, MAX_MODES + 1):
        mode = next((m for m in eigen.modes if m.number == k), None)
        row[f"mode{k}_kind"] = mode.kind if mode else None
        row[f"mode{k}_re_n"] = mode.eigenvalue_n.real if mode else None
        row[f"mode{k}_im_n"] = mode.eigenvalue_n.imag if mode else None
    row["largest_eigenvalue_over_n"] = eigen.largest_eigenvalue_over_n
    row["rigid_body_ratio"] = _num(eigen.rigid_body_ratio)
    row["stable"] = eigen.stable
    return row


def analyse_point(base: BaseInsect, point: SweepPoint) -> tuple[dict, dict]:
    """Trim, derivatives and eigenmodes of one grid point: (flat row, eigen detail for JSON).

    Raises :class:`SweepPointError` (``"<key> (<values>): <reason>"``) for implausible
    parameters or a trim that fails.
    """
    try:
        insect = insect_at(base, point)
    except InsectParameterError as error:
        raise SweepPointError.at(point, error) from None
    analysis = analyse_insect(insect, with_paper_check=False, with_control=False)
    if not analysis.ok:
        raise SweepPointError.at(point, analysis.error)
    return analysis_row(point, analysis), eigen_to_json(analysis.eigen)


def failed_row(point: SweepPoint, reason: str) -> dict:
    """The row of a point that failed: its values, ok False and the reason; no results."""
    row: dict[str, Any] = {"key": point.key, "index": point.index}
    row.update(dict(point.values))
    row.update({"ok": False, "error": reason})
    return row


def result_columns(varies, identify_columns: tuple[str, ...] = ()) -> list[str]:
    """Columns of the results table, in order."""
    cols = ["key", "index"] + [v.field for v in varies] + [
        "ok", "error", "trim_alpha_d_deg", "trim_alpha_u_deg", "trim_mean_stroke_deg",
        "weight_coefficient"]
    cols += [f"{name}_nd" for name in DERIVATIVE_NAMES]
    for k in range(1, MAX_MODES + 1):
        cols += [f"mode{k}_kind", f"mode{k}_re_n", f"mode{k}_im_n"]
    cols += ["largest_eigenvalue_over_n", "rigid_body_ratio", "stable"]
    return cols + list(identify_columns)
