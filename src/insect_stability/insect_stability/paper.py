"""The reference paper's tables, and Tables 4, 5 and 7 recomputed from its own Table 3.

Source: M. Sun, J. Wang and Y. Xiong (2007), "Dynamic flight stability of hovering insects",
Acta Mechanica Sinica 23:231-246, Tables 1-7; the bumblebee row of Tables 1 and 4 is from Sun &
Xiong (2005), J. Exp. Biol. 208:447-459, as quoted in the 2007 paper. The machine-readable copy
is the package data file ``data/paper_tables.json`` (its "source" field carries this citation).

:func:`eigen_from_paper_derivatives` feeds Table 3 and Table 1 (through ``load_insect`` and
``reference_scales`` for m+, I_y+, g+) into :mod:`insect_stability.linear_model` and
:mod:`insect_stability.approx_roots`, and checks every printed value of Tables 4, 5 and 7 (and
Table 2's C_G) against the recomputed one within a tolerance that is *derived*, not chosen:

* Table 3 prints each derivative to two decimals, so each true value lies within +-0.005 of
  the printed one;
* Table 1 prints the morphology and kinematics that set m+, I_y+, g+, c/U and n to 2-4
  figures (the hoverfly chord, 2.2 mm, to +-2.3 %), which moves every eigenvalue in U/c units
  through m+, I+, g+, and the n-unit values further through c/U and n. Table 3 rounding alone
  does not explain Tables 4, 5 and 7 (it leaves e.g. the cranefly and hawkmoth C_G of Table 2,
  which depends on Table 1 only, outside its printed +-0.005), so both are propagated;
* each rounding is propagated to first order as a worst case: every input is moved by +- its
  half unit alone, and the contributions (the larger of the two deviations) are summed;
* plus half a unit in the last printed digit of the checked value itself (Table 4 and 7 print
  three decimals, Table 5 phases whole degrees, Table 5 magnitudes as printed).

A printed value outside that tolerance is an inconsistency of the paper with itself. The one
known (``known_misprints`` in the json) -- Table 4, cranefly, mode-1 real part in n units,
printed 0.033 where Tables 1 and 3 give about 0.35 -- must be flagged by this check, not hidden;
it is marked ``known_misprint`` so the caller can tell it from an unexpected one.

Measured (see docs/paper_comparison.md): hoverfly and dronefly reproduce every checked value.
For the cranefly and hawkmoth a few values lie marginally outside (1-4.4 tolerances: the mode-1
real part, up to 6 %, and the small dw components and some phases of modes 1-2 in Table 5); no
single-derivative change or m+/I+/g+ rescaling removes them, so they are reported as they are.
The known misprint's real part is 94 tolerances out, the only *gross* inconsistency
(> GROSS_FACTOR); its imaginary part (0.733 for 0.723) is 1.5 tolerances out.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from dataclasses import dataclass
from importlib import resources


from insect_aero.insects import PAPER_INSECTS, load_insect
from insect_aero.nondim import ReferenceScales, reference_scales

from .approx_roots import ApproximateRoots, approximate_roots
from .derivatives import DERIVATIVE_NAMES, StabilityDerivatives
from .linear_model import (KIND_FAST_SUBSIDENCE, KIND_SLOW_SUBSIDENCE, KIND_STABLE_OSCILLATORY,
                           KIND_UNSTABLE_OSCILLATORY, EigenAnalysis, analyse_derivatives,
                           eigen_to_json, phase_deg_0_360)

#: Table 3 prints two decimals: each derivative is known to +-0.005.
TABLE3_ROUNDING_HALF_WIDTH = 0.005
#: Tables 4 and 7 print eigenvalues to three decimals; Table 5 phases to whole degrees.
TABLE4_HALF_UNIT = 0.0005
TABLE7_HALF_UNIT = 0.0005
TABLE5_PHASE_HALF_UNIT_DEG = 0.5
TABLE2_CG_HALF_UNIT = 0.005
#: A printed value more than this many tolerances away is a *gross* inconsistency (a digit slip,
#: like the known misprint at ~94 tolerances), as opposed to a marginal one (measured: at most
#: ~4.4 tolerances, cranefly and hawkmoth mode-1/mode-2 quantities), which an unreported
#: difference in the inputs (unrounded Table 1/3 values) can explain.
GROSS_FACTOR = 10.0

#: (table, insect, quantity) -> description, for the misprints listed in the json.
_CF_MISPRINT = ("Table 4 cranefly mode-1 pair in n units printed 0.033±0.733i; Tables 1 and 3 give "
                "about 0.35±0.72i (the U/c value 0.024±0.053i is consistent)")
KNOWN_MISPRINTS = {
    ("table4", "cranefly", "mode1_real_n"): _CF_MISPRINT,
    ("table4", "cranefly", "mode1_imag_n"): _CF_MISPRINT,
}

_COMPONENTS = ("du", "dw", "dq")


@functools.lru_cache(maxsize=1)
def _tables_text() -> str:
    return (resources.files("insect_stability") / "data" / "paper_tables.json").read_text(encoding="utf-8")


def load_paper_tables() -> dict:
    """The paper's tables (a fresh copy of the package data json)."""
    return json.loads(_tables_text())


def _row(table: str, insect: str) -> dict | None:
    t = load_paper_tables()[table]
    row = t["rows"].get(insect)
    if row is None:
        return None
    if isinstance(row, dict):
        return row
    return dict(zip(t["columns"], row))


def paper_derivatives(insect: str) -> StabilityDerivatives:
    """Table 3 for one of the four paper insects (KeyError naming the insect otherwise)."""
    row = _row("table3_derivatives_nondim", insect)
    if row is None:
        raise KeyError(f"the paper gives no Table 3 derivatives for {insect!r} "
                       f"(only for {', '.join(PAPER_INSECTS)})")
    return StabilityDerivatives.from_mapping(row)


def paper_values(insect: str) -> dict:
    """The paper's values for one insect, by table (absent tables are left out)."""
    out = {}
    names = {"table1": "table1_morphology_kinematics", "table2": "table2_equilibrium",
             "table3": "table3_derivatives_nondim", "table4": "table4_eigenvalues",
             "table5": "table5_eigenvectors", "table6": "table6_wingbeat_oscillation_amplitudes",
             "table7": "table7_approximate_eigenvalues_Uc"}
    for short, key in names.items():
        row = _row(key, insect)
        if row is not None:
            out[short] = row
    if out:
        out["source"] = load_paper_tables()["source"]
    return out


def _printed_half_unit(value) -> float:
    """Half a unit in the last significant printed digit of a Table 5 magnitude as stored in the
    json: a float keeps its decimals (0.0005 -> 5e-5, 3.0 -> 0.05); an integer's trailing zeros
    are not significant (Table 5 prints 1.4x10^2 -> 140 -> +-5; 23 -> +-0.5)."""
    if isinstance(value, int):
        digits = str(abs(value)).rstrip("0")
        zeros = len(str(abs(value))) - len(digits)
        return 0.5 * 10.0 ** zeros
    text = repr(float(value))
    if "e" in text or "E" in text:
        mantissa, exponent = text.lower().split("e")
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        return 0.5 * 10.0 ** (int(exponent) - decimals)
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0 ** (-decimals)


def _paper_modes(analysis: EigenAnalysis):
    """(oscillatory, fast, slow) modes in the paper's numbering, or ValueError."""
    osc = [m for m in analysis.modes if m.kind in (KIND_UNSTABLE_OSCILLATORY, KIND_STABLE_OSCILLATORY)]
    fast = analysis.modes_of_kind(KIND_FAST_SUBSIDENCE)
    slow = analysis.modes_of_kind(KIND_SLOW_SUBSIDENCE)
    if len(osc) != 1 or len(fast) != 1 or len(slow) != 1:
        raise ValueError(f"{analysis.source}: modes {[m.kind for m in analysis.modes]} do not have the "
                         "paper's structure (one oscillatory pair, two subsidences)")
    return osc[0], fast[0], slow[0]


def _quantities(analysis: EigenAnalysis, approx: ApproximateRoots) -> dict[tuple[str, str], float]:
    """Every checked quantity, keyed (table, column) with the json's column names."""
    m1, m2, m3 = _paper_modes(analysis)
    q = {
        ("table4", "mode1_real_Uc"): m1.eigenvalue_uc.real,
        ("table4", "mode1_imag_Uc"): m1.eigenvalue_uc.imag,
        ("table4", "mode2_Uc"): m2.eigenvalue_uc.real,
        ("table4", "mode3_Uc"): m3.eigenvalue_uc.real,
        ("table4", "mode1_real_n"): m1.eigenvalue_n.real,
        ("table4", "mode1_imag_n"): m1.eigenvalue_n.imag,
        ("table4", "mode2_n"): m2.eigenvalue_n.real,
        ("table4", "mode3_n"): m3.eigenvalue_n.real,
        ("table7", "mode1_real"): approx.oscillatory_uc.real,
        ("table7", "mode1_imag"): approx.oscillatory_uc.imag,
        ("table7", "mode2"): approx.lambda3_uc,
        ("table7", "mode3"): approx.lambda4_uc,
    }
    for k, mode in enumerate((m1, m2, m3), start=1):
        mag, phase = mode.magnitude, mode.phase_deg
        for i, comp in enumerate(_COMPONENTS):
            q[("table5", f"mode{k}_{comp}_magnitude")] = float(mag[i])
            q[("table5", f"mode{k}_{comp}_phase_deg")] = float(phase[i])
    return q


def _is_phase(key) -> bool:
    return key[1].endswith("_phase_deg")


def _deviation(key, a: float, b: float) -> float:
    if _is_phase(key):
        return abs((a - b + 180.0) % 360.0 - 180.0)
    return abs(a - b)


@dataclass(frozen=True)
class ValueCheck:
    table: str              # "table2", "table4", "table5", "table7"
    quantity: str           # the json column name (Table 5: "mode1_du_magnitude" etc.)
    printed: float          # the paper's value
    computed: float         # ours, from Table 3 + Table 1
    tolerance: float        # sum of the three parts below
    propagated_table3: float  # Table 3 two-decimal rounding, propagated
    propagated_table1: float  # Table 1 printed rounding, propagated (through m+, I+, g+, c/U, n)
    printed_half_unit: float  # half a unit of the checked value's own last printed digit
    within: bool
    known_misprint: bool    # one of KNOWN_MISPRINTS (reported, never hidden)
    note: str = ""

    @property
    def severity(self) -> float:
        """|computed - printed| / tolerance (phases wrapped); > 1 means outside."""
        dev = _deviation((self.table, self.quantity), self.computed, self.printed)
        return dev / self.tolerance if self.tolerance > 0.0 else math.inf

    @property
    def gross(self) -> bool:
        return self.severity > GROSS_FACTOR

    def as_dict(self) -> dict:
        return {"table": self.table, "quantity": self.quantity, "printed": self.printed,
                "computed": self.computed, "difference": self.computed - self.printed,
                "tolerance": self.tolerance, "propagated_table3_rounding": self.propagated_table3,
                "propagated_table1_rounding": self.propagated_table1,
                "printed_half_unit": self.printed_half_unit,
                "within_tolerance": self.within, "severity": self.severity,
                "gross": self.gross, "known_misprint": self.known_misprint,
                "note": self.note}


@dataclass(frozen=True)
class PaperReproduction:
    insect: str
    derivatives: StabilityDerivatives
    scales: ReferenceScales
    analysis: EigenAnalysis
    approx: ApproximateRoots
    checks: tuple[ValueCheck, ...]

    @property
    def inconsistencies(self) -> tuple[ValueCheck, ...]:
        """Every printed value outside its tolerance (known misprints included)."""
        return tuple(c for c in self.checks if not c.within)

    @property
    def gross_inconsistencies(self) -> tuple[ValueCheck, ...]:
        """Printed values more than GROSS_FACTOR tolerances away (digit slips)."""
        return tuple(c for c in self.checks if c.gross)

    @property
    def flagged_known_misprints(self) -> tuple[ValueCheck, ...]:
        return tuple(c for c in self.inconsistencies if c.known_misprint)

    @property
    def unexpected_inconsistencies(self) -> tuple[ValueCheck, ...]:
        return tuple(c for c in self.inconsistencies if not c.known_misprint)

    @property
    def missed_known_misprints(self) -> tuple[ValueCheck, ...]:
        """Known misprints that the check did *not* flag (should be empty)."""
        return tuple(c for c in self.checks if c.known_misprint and c.within)

    def to_json_dict(self) -> dict:
        out = eigen_to_json(self.analysis)
        out["derivatives_nd"] = self.derivatives.as_dict()
        out["approximate_eigenvalues_Uc"] = self.approx.as_dict()
        out["checks"] = [c.as_dict() for c in self.checks]
        out["n_checks"] = len(self.checks)
        out["inconsistencies"] = [c.as_dict() for c in self.inconsistencies]
        out["misprint_flagged"] = bool(self.flagged_known_misprints)
        out["unexpected_inconsistencies"] = len(self.unexpected_inconsistencies)
        out["gross_inconsistencies"] = [f"{c.table}.{c.quantity}" for c in self.gross_inconsistencies]
        out["tolerance_method"] = (
            "first-order worst case of the printed rounding of Table 3 (+-0.005 on each derivative) "
            "and of Table 1 (half a unit of each entry that enters m+, I+, g+, c/U, n), plus half a "
            "unit of the checked value's last printed digit")
        return out


def _printed_values(insect: str) -> dict[tuple[str, str], tuple[float, float]]:
    """(table, column) -> (printed value, half a printed unit)."""
    out = {}
    t4 = _row("table4_eigenvalues", insect)
    for col, value in (t4 or {}).items():
        out[("table4", col)] = (float(value), TABLE4_HALF_UNIT)
    t7 = _row("table7_approximate_eigenvalues_Uc", insect)
    for col, value in (t7 or {}).items():
        out[("table7", col)] = (float(value), TABLE7_HALF_UNIT)
    t5 = _row("table5_eigenvectors", insect)
    for mode_key, comps in (t5 or {}).items():
        for comp, (mag, phase) in zip(_COMPONENTS, comps):
            out[("table5", f"{mode_key}_{comp}_magnitude")] = (float(mag), _printed_half_unit(mag))
            out[("table5", f"{mode_key}_{comp}_phase_deg")] = (float(phase), TABLE5_PHASE_HALF_UNIT_DEG)
    return out


#: Half a unit of the last printed digit of the Table 1 entries that enter m+, I_y+, g+, c/U and
#: n (the others -- l_b, l_1, chi_0, beta, chi -- do not enter A once Table 3 is given). Taken
#: from the printed table (e.g. HF c = 2.2 mm -> +-0.05 mm; DF I_y = 0.70x10^-9 -> +-0.005x10^-9).
#: field of InsectParams -> (SI factor, {insect: half unit in Table 1 units})
TABLE1_HALF_UNITS = {
    "mass_kg": (1e-6, {"hoverfly": 0.05, "dronefly": 0.05, "cranefly": 0.05, "hawkmoth": 0.5}),
    "wing_length_m": (1e-3, {"hoverfly": 0.05, "dronefly": 0.05, "cranefly": 0.05, "hawkmoth": 0.05}),
    "mean_chord_m": (1e-3, {"hoverfly": 0.05, "dronefly": 0.005, "cranefly": 0.005, "hawkmoth": 0.005}),
    "r2_over_R": (1.0, dict.fromkeys(PAPER_INSECTS, 0.0005)),
    "pitch_inertia_kg_m2": (1.0, {"hoverfly": 0.005e-10, "dronefly": 0.005e-9, "cranefly": 0.005e-10,
                                  "hawkmoth": 0.005e-7}),
    "stroke_amplitude_rad": (math.pi / 180.0, dict.fromkeys(PAPER_INSECTS, 0.5)),
    "wingbeat_frequency_hz": (1.0, {"hoverfly": 0.5, "dronefly": 0.5, "cranefly": 0.05, "hawkmoth": 0.05}),
}


def _evaluate(derivatives: StabilityDerivatives, insect) -> dict:
    scales = reference_scales(insect)
    q = _quantities(analyse_derivatives(derivatives, scales, source="perturbed"),
                    approximate_roots(derivatives, scales))
    q[("table2", "CG")] = scales.weight_coefficient
    return q


def propagated_half_widths(derivatives: StabilityDerivatives, insect,
                           half_width: float = TABLE3_ROUNDING_HALF_WIDTH) -> tuple[dict, dict]:
    """First-order worst-case propagation of the printed rounding to every checked quantity.

    Each input is moved by +- its half unit alone; its contribution is the larger of the two
    deviations, and the half-width is the sum of the contributions (the worst case of a linear
    response over the box; a small box about simple eigenvalues is linear to first order).
    Returns (Table 3 part, Table 1 part), each {(table, column): half-width}.
    """
    center = _evaluate(derivatives, insect)
    base = derivatives.as_dict()
    t3 = dict.fromkeys(center, 0.0)
    for name in DERIVATIVE_NAMES:
        dev = dict.fromkeys(center, 0.0)
        for sign in (-1.0, 1.0):
            perturbed = StabilityDerivatives.from_mapping({**base, name: base[name] + sign * half_width})
            q = _evaluate(perturbed, insect)
            for key in center:
                dev[key] = max(dev[key], _deviation(key, q[key], center[key]))
        for key in center:
            t3[key] += dev[key]
    t1 = dict.fromkeys(center, 0.0)
    for field, (factor, halves) in TABLE1_HALF_UNITS.items():
        h = halves.get(insect.name)
        if h is None:
            continue
        dev = dict.fromkeys(center, 0.0)
        for sign in (-1.0, 1.0):
            moved = dataclasses.replace(insect, **{field: getattr(insect, field) + sign * h * factor})
            q = _evaluate(derivatives, moved)
            for key in center:
                dev[key] = max(dev[key], _deviation(key, q[key], center[key]))
        for key in center:
            t1[key] += dev[key]
    return t3, t1


def eigen_from_paper_derivatives(insect_name: str) -> PaperReproduction:
    """Tables 4, 5 and 7 (and Table 2's C_G) recomputed from the paper's Table 3 and Table 1,
    each printed value checked against the recomputed one within the rounding-propagated
    tolerance (see the module docstring)."""
    derivatives = paper_derivatives(insect_name)
    insect = load_insect(insect_name)
    scales = reference_scales(insect)
    analysis = analyse_derivatives(derivatives, scales, source="paper Table 3")
    approx = approximate_roots(derivatives, scales)
    computed = _quantities(analysis, approx)
    computed[("table2", "CG")] = scales.weight_coefficient
    width_t3, width_t1 = propagated_half_widths(derivatives, insect)

    printed_values = {}
    t2 = _row("table2_equilibrium", insect_name)
    if t2 is not None:
        printed_values[("table2", "CG")] = (float(t2["CG"]), TABLE2_CG_HALF_UNIT)
    printed_values.update(_printed_values(insect_name))
    checks = []
    for key, (printed, half_unit) in printed_values.items():
        value = computed[key]
        tol = width_t3[key] + width_t1[key] + half_unit
        within = _deviation(key, value, printed) <= tol
        misprint = KNOWN_MISPRINTS.get((key[0], insect_name, key[1]))
        note = misprint or ""
        if not within and not misprint:
            note = "printed value inconsistent with Tables 1 and 3"
        checks.append(ValueCheck(key[0], key[1], printed, float(value), float(tol),
                                 float(width_t3[key]), float(width_t1[key]), float(half_unit),
                                 bool(within), misprint is not None, note))
    return PaperReproduction(insect_name, derivatives, scales, analysis, approx, tuple(checks))


__all__ = ["KNOWN_MISPRINTS", "PaperReproduction", "ValueCheck", "eigen_from_paper_derivatives",
           "load_paper_tables", "paper_derivatives", "paper_values", "propagated_half_widths",
           "phase_deg_0_360"]
