"""The number and table formatters of every text, Markdown and JSON output (``insect-hover
analyze``, ``identify``, ``analyze-bag``, the demo's report): one place, so that the same value
prints the same way everywhere.

JSON: :func:`json_number` (nan/inf/None -> null), :func:`json_pair` (complex -> [re, im]).
Text: :func:`number` (fixed or scientific by magnitude, numerical zeros as 0), :func:`complex_pm`
(``a±bi`` with :func:`number`), :func:`signed_complex` (``+a+bi``), :func:`signed_complex_pm`
(``+a ± bi``), :func:`ours_paper_diff`; tables: :func:`render_table` (plain text or Markdown).
"""

from __future__ import annotations

import math


def json_number(x) -> float | None:
    """JSON-safe float: None, nan and inf become None."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def json_pair(z: complex) -> list:
    """[real, imag] of a complex number."""
    return [float(z.real), float(z.imag)]


def number(x, digits: int = 3) -> str:
    """``digits`` decimals, or scientific below 10**-digits and from 1e5; "-" for None / nan /
    inf; a string is kept."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    if isinstance(x, str):
        return x
    if abs(x) < 1e-10:          # numerical zeros (e.g. the symmetric dronefly's Zu, Mw) print as 0
        x = 0.0
    if x != 0.0 and (abs(x) < 10.0 ** (-digits) or abs(x) >= 1e5):
        return f"{x:.{max(digits - 1, 1)}e}"
    return f"{x:.{digits}f}"


def _plus_minus(z, real_text, imag_text, separator: str) -> str:
    """A conjugate pair by one member: ``real_text(Re) separator imag_text(|Im|) i``; the real
    part alone for a real number; "-" for None."""
    if z is None:
        return "-"
    if z.imag == 0.0:
        return real_text(z.real)
    return f"{real_text(z.real)}{separator}{imag_text(abs(z.imag))}i"


def complex_pm(z, digits: int = 4) -> str:
    """``a±bi`` with :func:`number`; "-" for None."""
    def text(x):
        return number(x, digits)
    return _plus_minus(z, text, text, "±")


def signed_complex(z: complex, digits: int = 5) -> str:
    """``+a+bi`` / ``+a-bi``, or ``+a`` for a real number."""
    if z.imag == 0.0:
        return f"{z.real:+.{digits}f}"
    return f"{z.real:+.{digits}f}{'+' if z.imag >= 0 else '-'}{abs(z.imag):.{digits}f}i"


def signed_complex_pm(z, digits: int = 5) -> str:
    """``+a ± bi``, ``+a`` for a real number, "-" for None."""
    return _plus_minus(z, lambda x: f"{x:+.{digits}f}", lambda x: f"{x:.{digits}f}", " ± ")


def ours_paper_diff(ours, paper, digits: int = 3) -> list[str]:
    """[ours, paper, ours - paper] with :func:`number` ("-" where either is missing)."""
    diff = None if ours is None or paper is None else ours - paper
    return [number(ours, digits), number(paper, digits), number(diff, digits)]


def render_table(title: str, header: list[str], rows: list[list[str]], markdown: bool = False,
                 align: str = "left") -> str:
    """The title, then the table: Markdown (``|`` in a cell escaped), or plain text in columns
    two spaces apart, justified ``align`` ("left" or "right"), the header underlined."""
    if markdown:
        header = [h.replace("|", "\\|") for h in header]
        rows = [[c.replace("|", "\\|") for c in r] for r in rows]
        lines = [f"**{title}**", "", "| " + " | ".join(header) + " |",
                 "|" + "|".join("---" for _ in header) + "|"]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines) + "\n"
    if align not in ("left", "right"):
        raise ValueError(f"align must be 'left' or 'right', not {align!r}")
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(header)]

    def line(cells) -> str:
        return "  ".join(c.ljust(w) if align == "left" else c.rjust(w) for c, w in zip(cells, widths))
    lines = [title, line(header), "  ".join("-" * w for w in widths)]
    lines += [line(r) for r in rows]
    return "\n".join(lines) + "\n"
