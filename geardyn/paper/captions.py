"""The paper's figure captions, in words, for the titles of the reproduced figures.

The first clause of each caption of Kahraman & Singh (1991), with the symbols the extraction
garbled read per ERRATA.md (``y_{R2a}``, ``P_n``, ``y_{viv}`` ... are y_g1a, y_g2a, p_a). The
parameter lists are left out: report.html gives each figure's full set beside it.
"""

from __future__ import annotations

import re
import textwrap

__all__ = ["CAPTIONS", "CAPTION_CLASS", "caption_title", "wrap"]

_VS = r"versus $\Omega_h$"
CAPTIONS = {
    3: "Exact and approximate bearing deflection functions",
    4: "Comparison of harmonic balance method (triangles) and digital simulation (lines)",
    5: "Frequency responses with the exact and approximate bearing displacement functions",
    6: rf"$y_{{g2a}}$ {_VS} for the case of uncoupled modes",
    7: rf"$p_a$ {_VS} for the case of uncoupled modes",
    8: rf"$y_{{g2a}}$ {_VS} for the case of coupled modes",
    9: rf"$p_a$ {_VS} for the case of coupled modes",
    10: "Frequency responses due to internal static transmission error and external torque "
        "excitation",
    11: "A non-harmonic period-one response",
    12: "A period-two subharmonic response",
    13: "A period-six (ultra)subharmonic response",
    14: "A quasi-periodic response",
    15: "A chaotic response",
    16: r"FFT spectra of $y_{g2}(t)$ for the responses given in Figures 11-15",
    17: "Period-doubling route to chaos",
    18: "Quasi-periodic route to chaos",
    19: rf"$y_{{g1a}}$ {_VS}: backlash, linear bearings, $\hat{{k}}$ = 1, 5, 10",
    20: rf"$p_a$ {_VS}: backlash, linear bearings, $\hat{{k}}$ = 1, 5, 10",
    21: rf"$y_{{g1a}}$ {_VS}: backlash, linear bearings, $F_{{ah}}$ = 0.05, 0.1",
    22: rf"$p_a$ {_VS}: backlash, linear bearings, $F_{{ah}}$ = 0.05, 0.1",
    23: rf"$y_{{g1a}}$ {_VS} for the case of roller bearings, $\hat{{k}}$ = 1, 5, 10",
    24: rf"$p_a$ {_VS} for the case of roller bearings, $\hat{{k}}$ = 1, 5, 10",
    25: rf"$y_{{g1a}}$ {_VS} for the case of roller bearings, three load cases",
    26: rf"$p_a$ {_VS} for the case of roller bearings, three load cases",
    27: rf"$y_{{g1a}}$ {_VS} for the case of deep-groove ball bearings",
    28: rf"$p_a$ {_VS} for the case of deep-groove ball bearings",
    29: "Comparison of theory with Munro's experiment at the design load",
    30: "Effect of (a) alternating load and (b) damping on the dynamic transmission error "
        "spectrum at the design load",
    31: "Comparison of theory with Munro's experiment at 3/4 of the design load",
    32: "Comparison of theory with Munro's experiment at 1/2 of the design load",
    33: "Comparison of theory with Munro's experiment at 1/4 of the design load",
}  # fmt: skip

#: the class (kind, period) that the caption of each of Figs 11-15 states for its motion
CAPTION_CLASS = {11: ("period-one-nonharmonic", None), 12: ("subharmonic", 2),
                 13: ("subharmonic", 6), 14: ("quasi-periodic", None), 15: ("chaotic", None)}
#: the class geardyn measured, as :attr:`geardyn.SteadyState.label` writes it in a title
_MEASURED = re.compile(r"geardyn: \((?:[ivx]+|\?)\) ([a-z-]+)(?:, period (\d+))?")
_NAME = re.compile(r"^fig(\d+)([a-z]?)(?:-(.*))?$")
_OWN_PREFIX = re.compile(r"^Fig\.\s*\d+[a-z]?(?:\([a-z]\))?\s*[:.]?\s*")


def caption_title(name: str, current: str | None) -> str | None:
    """Title of the reproduced figure ``name`` ("fig19", "fig30a", "fig17-1.4", ...).

    First line: "Fig. N(x). <the paper's caption words>"; then what the figure itself said
    (with its own "Fig. N:" prefix dropped), e.g. geardyn's class of the motion shown. None
    for a figure that is not one of the paper's.

    A caption that states a class (Figs 11-15: "A period-two subharmonic response") is the
    paper's claim: where the figure says geardyn measured another class ("geardyn: (iv)
    quasi-periodic"), the first line reads "Fig. N. paper: a period-two subharmonic
    response", so that the title never states, as what is shown, a class that is not.
    """
    m = _NAME.match(name)
    if m is None or int(m.group(1)) not in CAPTIONS:
        return None
    number, panel = int(m.group(1)), m.group(2)
    words = CAPTIONS[number]
    if _contradicted(number, current or ""):
        words = f"paper: {words[0].lower()}{words[1:]}"
    head = f"Fig. {number}{f'({panel})' if panel else ''}. {words}"
    rest = _OWN_PREFIX.sub("", (current or "").strip())
    if rest and rest.lower() in head.lower():
        rest = ""  # the figure's own title only repeated the caption
    return head if not rest else f"{head}\n{rest}"


def _contradicted(number: int, current: str) -> bool:
    """Whether the figure's own title says geardyn measured another class than the one the
    caption of Fig. ``number`` states."""
    claim = CAPTION_CLASS.get(number)
    found = _MEASURED.search(current)
    if claim is None or found is None:
        return False
    period = int(found.group(2)) if found.group(2) else None
    return (found.group(1), period) != claim


def wrap(title: str, width_in: float, fontsize: float) -> str:
    """``title`` broken into lines that fit ``width_in`` inches at ``fontsize`` points
    (never inside a math-text ``$...$`` span)."""
    chars = max(30, int(width_in * 72.0 / (0.55 * fontsize)))
    out: list[str] = []
    for line in title.split("\n"):
        parts = line.split("$")
        # protect the spaces of math spans (odd parts) from the wrapper
        line = "$".join(p.replace(" ", "\0") if i % 2 else p for i, p in enumerate(parts))
        out.extend(s.replace("\0", " ") for s in textwrap.wrap(line, chars) or [""])
    return "\n".join(out)
