"""Insect parameter sets: the paper's Table 1 plus what a blade-element and inertia model needs.

A parameter file (YAML) has two sections:

``table1``  the 12 columns of Sun, Wang & Xiong (2007) Table 1, in the units of the table;
``model``   every other number, each a mapping ``{value: ..., source: "..."}`` whose source names
            the reference it comes from or says ``ASSUMPTION``.

:func:`load_insect` accepts a built-in name (``hoverfly``, ``dronefly``, ``cranefly``,
``hawkmoth``, ``bumblebee``) or a path, validates every field once and returns a frozen
:class:`InsectParams` in SI units. A bad file raises :class:`InsectParameterError`, one line
``<file>: <section>.<field>: <reason>``: not UTF-8, not YAML, a duplicate or unknown key, a value
that is not a finite number (booleans and integers too large for a float included), a value
outside its plausible range (:data:`TABLE1_RANGES`, :data:`MODEL_RANGES`, each with its source
or marked ASSUMPTION; docs/physics.md) or fields that do not fit together (no Ellington
planform, body density, pitch radius of gyration). Floats are read as in YAML 1.2 (``2e-10``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import yaml

BUILTIN_INSECTS = ("hoverfly", "dronefly", "cranefly", "hawkmoth", "bumblebee")
#: The four insects whose aerodynamic derivatives the paper computed (Tables 2, 3, 5, 6, 7).
PAPER_INSECTS = ("hoverfly", "dronefly", "cranefly", "hawkmoth")


class InsectParameterError(ValueError):
    """An insect parameter file is missing a field or holds a non-physical value."""


@dataclass(frozen=True)
class PlausibleRange:
    """Bounds of a field that a hovering insect can have, in the file's units, and their source.

    A value outside is refused: it is a typo or a unit slip (grams for mg), and the models here
    (Table 1 morphology, quasi-steady blade elements) would only produce garbage from it."""

    low: float
    high: float
    source: str


_TABLE1 = "Sun, Wang & Xiong (2007) Table 1"
_ELLINGTON = "Ellington (1984b, Phil Trans R Soc B 305:17-40)"
# name in file -> plausible range. Table 1 spans its four insects; a bound beyond that is
# marked ASSUMPTION (docs/physics.md, "Plausibility ranges of an insect file").
TABLE1_RANGES: dict[str, PlausibleRange] = {
    "mass_mg": PlausibleRange(1e-3, 5e4, f"ASSUMPTION: fairyflies (~1 ug) to the heaviest beetles "
                                          f"(~50 g); {_TABLE1}: 11.4-1648 mg"),
    "wing_length_mm": PlausibleRange(0.1, 150.0, f"ASSUMPTION: 0.1-150 mm; {_TABLE1}: 9.3-51.9 mm"),
    "mean_chord_mm": PlausibleRange(0.02, 100.0, f"ASSUMPTION: 0.02-100 mm; {_TABLE1}: 2.2-18.3 mm"),
    "r2_over_R": PlausibleRange(0.45, 0.70, f"{_ELLINGTON}: r2/R of the insects measured lies "
                                            "in 0.49-0.63 (bounds widened by 0.04-0.07)"),
    "body_length_over_R": PlausibleRange(0.5, 3.0, f"ASSUMPTION: 0.5-3; {_TABLE1}: 0.81-1.22"),
    "l1_over_body_length": PlausibleRange(0.0, 0.5, "ASSUMPTION: the wing hinge lies within half a "
                                                    f"body length of the centre of mass; {_TABLE1}: 0.12-0.27"),
    "free_body_angle_deg": PlausibleRange(20.0, 90.0, f"ASSUMPTION: 20-90 deg; {_ELLINGTON}/{_TABLE1}: 50-73"),
    "pitch_inertia_kg_m2": PlausibleRange(1e-14, 1e-4, "ASSUMPTION: 1e-14-1e-4 kg m^2 (with the radius "
                                                       f"of gyration check below); {_TABLE1}: 0.95e-10-2.08e-7"),
    "stroke_amplitude_deg": PlausibleRange(30.0, 180.0, "a wing cannot sweep more than 180 deg; lower "
                                                        f"bound ASSUMPTION; {_TABLE1}: 90-121"),
    "wingbeat_frequency_hz": PlausibleRange(5.0, 1100.0, "ASSUMPTION: butterflies (~5 Hz) to "
                                                         f"midges (~1000 Hz); {_TABLE1}: 26.3-160"),
    "stroke_plane_angle_deg": PlausibleRange(-30.0, 60.0, f"ASSUMPTION: -30-60 deg; {_TABLE1}: 0-6"),
    "body_angle_deg": PlausibleRange(10.0, 90.0, f"ASSUMPTION: 10-90 deg; {_TABLE1}: 43-51"),
}
MODEL_RANGES: dict[str, PlausibleRange] = {
    "air_density_kg_m3": PlausibleRange(0.5, 1.5, "ASSUMPTION: air from ~6000 m altitude (0.66) to "
                                                  "cold sea level (1.34); ISA sea level 1.225"),
    "gravity_m_s2": PlausibleRange(9.7, 9.9, "Earth's surface gravity, 9.78-9.83 m/s^2"),
    "wing_mass_fraction": PlausibleRange(1e-4, 0.05, f"ASSUMPTION around {_ELLINGTON} Table 1 "
                                                     "(one wing 0.1-3 % of the insect's mass)"),
    "pitch_axis_from_leading_edge_nd": PlausibleRange(0.0, 0.5, "ASSUMPTION: the flip axis lies in "
                                                                "the front half of the chord"),
    "flip_fraction": PlausibleRange(0.05, 0.5, "ASSUMPTION: each of the two flips per wingbeat lasts "
                                               "5-50 % of the period"),
}
#: I_y / (m l_b^2): a body whose mass lies within half a body length of its centre of mass has
#: at most 0.25; a uniform rod has 1/12. Table 1 gives 0.035-0.072; lower bound ASSUMPTION.
GYRATION_RANGE = PlausibleRange(0.01, 0.25, "a body within +-l_b/2 of its centre of mass has at "
                                            f"most 0.25 (uniform rod 1/12); {_TABLE1}: 0.035-0.072")
#: m / l_b^3 in kg/m^3: catches a mass in the wrong unit. Table 1 gives 9-27; bounds ASSUMPTION.
BODY_DENSITY_RANGE = PlausibleRange(2.0, 200.0, f"ASSUMPTION: 2-200 kg/m^3; {_TABLE1}: 9-27 "
                                                "(a mass written in g or ug falls far outside)")

_TOP_LEVEL_FIELDS = ("name", "table1", "model")
_MODEL_ENTRY_FIELDS = ("value", "source")


@dataclass(frozen=True)
class InsectParams:
    """One insect, SI units. Angles in radians. See the module docstring for the sources."""

    name: str
    mass_kg: float                    # m, whole insect (Table 1)
    wing_length_m: float              # R
    mean_chord_m: float               # c = S / R
    r2_over_R: float                  # non-dimensional radius of the 2nd moment of wing area
    body_length_m: float              # l_b
    hinge_to_cg_m: float              # l_1, wing-base axis to centre of mass
    free_body_angle_rad: float        # chi_0 (Ellington's free-hanging angle)
    pitch_inertia_kg_m2: float        # I_y of the body about its centre of mass
    stroke_amplitude_rad: float       # Phi
    wingbeat_frequency_hz: float      # n
    stroke_plane_angle_rad: float     # beta
    body_angle_rad: float             # chi (hover)
    air_density_kg_m3: float
    gravity_m_s2: float
    wing_mass_kg: float               # one wing
    pitch_axis_from_leading_edge_nd: float
    flip_fraction: float
    sources: Mapping[str, str]        # model field -> its source text

    @property
    def wing_area_m2(self) -> float:
        """Area S of one wing (S = R c)."""
        return self.wing_length_m * self.mean_chord_m

    @property
    def body_mass_kg(self) -> float:
        """Mass of the wingless body, m_bd = m - 2 m_wg (paper Eq. 6-7)."""
        return self.mass_kg - 2.0 * self.wing_mass_kg


def _number(where: str, raw: Any) -> float:
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise InsectParameterError(f"{where}: expected a number, got {raw!r}")
    try:
        value = float(raw)
    except OverflowError:
        raise InsectParameterError(f"{where}: {str(raw)[:12]}... is too large for a number") from None
    if not math.isfinite(value):
        raise InsectParameterError(f"{where}: must be finite, got {raw!r}")
    return value


def _check_range(where: str, value: float, bounds: PlausibleRange) -> None:
    if not bounds.low <= value <= bounds.high:
        raise InsectParameterError(
            f"{where}: {value:g} is outside the plausible range [{bounds.low:g}, {bounds.high:g}] "
            f"({bounds.source})")


def _check_derived_range(value: float, bounds: PlausibleRange, what: str) -> None:
    """A quantity derived from several fields; ``what`` names the fields and the value."""
    if not bounds.low <= value <= bounds.high:
        raise InsectParameterError(
            f"{what}, outside the plausible range [{bounds.low:g}, {bounds.high:g}] ({bounds.source})")


def _check_fields(origin: str, section: str, mapping: Mapping, known) -> None:
    unknown = [str(k) for k in mapping if k not in known]
    if unknown:
        label = f"{origin}: {section}: " if section else f"{origin}: "
        raise InsectParameterError(
            f"{label}unknown field {', '.join(map(repr, unknown))} (known: {', '.join(known)})")


def insect_from_mapping(data: Mapping[str, Any], origin: str = "<mapping>") -> InsectParams:
    """Validate a parsed parameter file and build :class:`InsectParams` (SI units).

    Every error names ``origin`` (the file) and the field: ``<file>: table1.mass_mg: <reason>``.
    """
    if not isinstance(data, Mapping):
        raise InsectParameterError(f"{origin}: top level must be a mapping with 'name', 'table1', 'model'")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise InsectParameterError(f"{origin}: 'name' must be a non-empty string")
    table1 = data.get("table1")
    model = data.get("model")
    if not isinstance(table1, Mapping):
        raise InsectParameterError(f"{origin}: missing section 'table1'")
    if not isinstance(model, Mapping):
        raise InsectParameterError(f"{origin}: missing section 'model'")
    _check_fields(origin, "", data, _TOP_LEVEL_FIELDS)
    _check_fields(origin, "table1", table1, tuple(TABLE1_RANGES))
    _check_fields(origin, "model", model, tuple(MODEL_RANGES))

    t1: dict[str, float] = {}
    for key, bounds in TABLE1_RANGES.items():
        where = f"{origin}: table1.{key}"
        if key not in table1:
            raise InsectParameterError(f"{where}: missing")
        t1[key] = _number(where, table1[key])
        _check_range(where, t1[key], bounds)
    md: dict[str, float] = {}
    sources: dict[str, str] = {}
    for key, bounds in MODEL_RANGES.items():
        where = f"{origin}: model.{key}"
        if key not in model:
            raise InsectParameterError(f"{where}: missing")
        entry = model[key]
        if not isinstance(entry, Mapping) or "value" not in entry:
            raise InsectParameterError(f"{where}: expected a mapping {{value: ..., source: '...'}}")
        _check_fields(origin, f"model.{key}", entry, _MODEL_ENTRY_FIELDS)
        source = entry.get("source")
        if not isinstance(source, str) or not source.strip():
            raise InsectParameterError(
                f"{where}: every number not in Table 1 needs a 'source' (or 'ASSUMPTION: ...')")
        md[key] = _number(where, entry["value"])
        _check_range(where, md[key], bounds)
        sources[key] = source
    _check_consistency(origin, t1)

    mass_kg = t1["mass_mg"] * 1e-6
    wing_mass_kg = md["wing_mass_fraction"] * mass_kg
    body_length_m = t1["body_length_over_R"] * t1["wing_length_mm"] * 1e-3
    return InsectParams(
        name=name.strip(),
        mass_kg=mass_kg,
        wing_length_m=t1["wing_length_mm"] * 1e-3,
        mean_chord_m=t1["mean_chord_mm"] * 1e-3,
        r2_over_R=t1["r2_over_R"],
        body_length_m=body_length_m,
        hinge_to_cg_m=t1["l1_over_body_length"] * body_length_m,
        free_body_angle_rad=math.radians(t1["free_body_angle_deg"]),
        pitch_inertia_kg_m2=t1["pitch_inertia_kg_m2"],
        stroke_amplitude_rad=math.radians(t1["stroke_amplitude_deg"]),
        wingbeat_frequency_hz=t1["wingbeat_frequency_hz"],
        stroke_plane_angle_rad=math.radians(t1["stroke_plane_angle_deg"]),
        body_angle_rad=math.radians(t1["body_angle_deg"]),
        air_density_kg_m3=md["air_density_kg_m3"],
        gravity_m_s2=md["gravity_m_s2"],
        wing_mass_kg=wing_mass_kg,
        pitch_axis_from_leading_edge_nd=md["pitch_axis_from_leading_edge_nd"],
        flip_fraction=md["flip_fraction"],
        sources=dict(sources),
    )


def _check_consistency(origin: str, t1: Mapping[str, float]) -> None:
    """Checks across fields: the planform exists, the radius of gyration and the body density
    are those of an insect (each error names the field most likely wrong)."""
    from .planform import beta_planform   # planform imports this module
    try:
        beta_planform(t1["r2_over_R"])
    except InsectParameterError as error:
        raise InsectParameterError(f"{origin}: {error}") from None
    mass_kg = t1["mass_mg"] * 1e-6
    body_length_m = t1["body_length_over_R"] * t1["wing_length_mm"] * 1e-3
    density = mass_kg / body_length_m ** 3
    _check_derived_range(
        density, BODY_DENSITY_RANGE,
        f"{origin}: table1.mass_mg: {t1['mass_mg']:g} mg with a body length of "
        f"{body_length_m * 1e3:.3g} mm gives a body density m/l_b^3 = {density:.3g} kg/m^3")
    gyration = t1["pitch_inertia_kg_m2"] / (mass_kg * body_length_m ** 2)
    _check_derived_range(
        gyration, GYRATION_RANGE,
        f"{origin}: table1.pitch_inertia_kg_m2: {t1['pitch_inertia_kg_m2']:g} gives a radius of "
        f"gyration I/(m l_b^2) = {gyration:.3g}")


def builtin_insect_path(name: str) -> Path:
    """Path of a built-in parameter file."""
    return Path(str(resources.files("insect_aero") / "data" / "insects" / f"{name}.yaml"))


class _DuplicateKey(yaml.YAMLError):
    def __init__(self, key, mark):
        super().__init__(f"line {mark.line + 1}: duplicate key {key!r}")


class _Loader(yaml.SafeLoader):
    """Safe YAML with floats as YAML 1.2 reads them (``2e-10``, ``1E5``; YAML 1.1 needs a dot
    and PyYAML reads them as strings) and duplicate keys refused."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
            except TypeError:       # an unhashable key: the base class reports it
                break
            if duplicate:
                raise _DuplicateKey(key, key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def _yaml_error(path: Path, error: yaml.YAMLError) -> str:
    """One line: the problem and where it is."""
    problem = getattr(error, "problem", None) or str(error).splitlines()[0]
    mark = getattr(error, "problem_mark", None)
    where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
    return f"{path}: not valid YAML: {problem}{where}"


def load_insect(name_or_path: str | Path) -> InsectParams:
    """Load a built-in insect by name, or a user's YAML file by path.

    Raises :class:`InsectParameterError` (a ``ValueError``) for an unknown name, an unreadable
    or malformed file, or a non-physical value; the message names the field and the reason.
    """
    data, origin = read_insect_file(name_or_path)
    return insect_from_mapping(data, origin=origin)


def read_insect_file(name_or_path: str | Path) -> tuple[Any, str]:
    """The parsed, not yet validated, content of a built-in insect's or a user's file and the
    file's path (for :func:`insect_from_mapping`; a sweep writes its fields into a copy).

    Raises :class:`InsectParameterError` for an unknown name or an unreadable or malformed file.
    """
    text_name = str(name_or_path)
    if text_name in BUILTIN_INSECTS:
        path = builtin_insect_path(text_name)
    else:
        path = Path(text_name)
        if not path.suffix and not path.exists():
            raise InsectParameterError(
                f"unknown insect {text_name!r}: choose one of {', '.join(BUILTIN_INSECTS)} "
                "or give the path of a YAML parameter file")
    if path.is_dir():
        raise InsectParameterError(f"{path}: is a directory, not an insect YAML file")
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InsectParameterError(f"{path}: no such file") from None
    except OSError as exc:
        raise InsectParameterError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InsectParameterError(
            f"{path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})") from None
    try:
        data = yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader
    except _DuplicateKey as exc:
        raise InsectParameterError(f"{path}: {exc}") from None
    except yaml.YAMLError as exc:
        raise InsectParameterError(_yaml_error(path, exc)) from None
    return data, str(path)
