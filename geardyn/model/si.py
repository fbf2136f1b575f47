"""The SI inputs of :meth:`GearRotorSystem.from_physical`: their units, and which values are
plausible for a real gear pair.

A value outside the plausible range is almost always a unit slip (millimetres given as
metres, a 1 m transmission error for 1 um): :func:`check_plausible` refuses it with a
:class:`~geardyn.ParameterError` that names the field, the value, its unit and the
plausible range, or, with ``strict=False``, warns with a :class:`ImplausibleInputWarning`
and lets it through (a model of something that is not a gear pair on purpose).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .._validate import GeardynWarning, ParameterError

__all__ = ["SI_UNITS", "SI_PARAMETERS", "ImplausibleInputWarning", "check_plausible"]

#: unit and long name of every SI input of from_physical (and of the frequency names)
SI_UNITS = {
    "m_g1": ("kg", "mass of gear 1"), "m_g2": ("kg", "mass of gear 2"),
    "I_g1": ("kg m2", "polar inertia of gear 1"), "I_g2": ("kg m2", "polar inertia of gear 2"),
    "d_g1": ("m", "base-circle diameter of gear 1"),
    "d_g2": ("m", "base-circle diameter of gear 2"),
    "k_h": ("N/m", "mean mesh stiffness"),
    "k_b1": ("N/m", "bearing stiffness 1"), "k_b2": ("N/m", "bearing stiffness 2"),
    "c_h": ("N s/m", "mesh damping"),
    "c_b1": ("N s/m", "bearing damping 1"), "c_b2": ("N s/m", "bearing damping 2"),
    "backlash": ("m", "total backlash 2 b_h"),
    "clearance1": ("m", "total radial clearance of bearing 1 (2 b_b1)"),
    "clearance2": ("m", "total radial clearance of bearing 2 (2 b_b2)"),
    "T_mean": ("N m", "mean input torque T_g1m"),
    "T_alt": ("N m", "input torque fluctuation amplitude T_g1a"),
    "F_b1": ("N", "radial preload of bearing 1"), "F_b2": ("N", "radial preload of bearing 2"),
    "e_amp": ("m", "static transmission error amplitude (harmonic 1)"),
    "b_c": ("m", "characteristic length b_c"),
    "rpm": ("rpm", "speed of gear 1 (revolutions per minute)"),
    "hz": ("Hz", "mesh (excitation) frequency"),
}  # fmt: skip

#: SI inputs a study may vary (a system built with from_physical is rebuilt with one changed)
SI_PARAMETERS = ("T_mean", "backlash", "clearance1", "clearance2", "e_amp", "T_alt", "F_b1",
                 "F_b2", "k_h", "k_b1", "k_b2", "c_h", "c_b1", "c_b2", "m_g1", "m_g2", "I_g1",
                 "I_g2", "d_g1", "d_g2")  # fmt: skip

# Plausible ranges, from real gear data (the limits are generous: a factor 5 to 20 beyond
# the largest real values, so that only unit slips are caught, not unusual gears):
# - backlash: recommended normal backlash (AGMA 2002, ISO/TR 10064-2) is 0.05-0.5 mm for
#   modules 1-10 mm and about 1-2 mm for the module-25+ gears of mills and ships: <= 10 mm.
# - bearing clearances: the radial internal clearance of rolling bearings (ISO 5753, group
#   C5, bores up to 1 m) stays below about 1 mm; journal bearings run at 1-2 per mille of the
#   shaft diameter: <= 10 mm.
# - transmission error: static TE amplitudes of real gears are 0.1-100 um (ISO 1328 pitch
#   and profile deviations of coarse grade-12 gears are about 100 um): <= 1 mm; and it is of
#   the order of the backlash or below (the paper's F_ah <= 1 with b_c = b_h): <= 100 x the
#   backlash when there is one.
# - mean load: the static mesh deflection F_m / k_h under rated load is 5-50 um (ISO 6336
#   single stiffness c' ~ 14 N/(mm um)); 1 mm would break the teeth: <= 1 mm.
BACKLASH_MAX = 10e-3
CLEARANCE_MAX = 10e-3
TE_MAX = 1e-3
TE_OVER_BACKLASH_MAX = 100.0
DEFLECTION_MAX = 1e-3


class ImplausibleInputWarning(GeardynWarning):
    """An SI input of from_physical outside the range of real gears, let through with
    ``strict=False``."""


def _um(x: float) -> str:
    return f"{x * 1e6:.4g} um"


def _problems(si: dict, F_mean: float) -> list[str]:
    """One message per implausible input (empty: all plausible)."""
    out = []
    for name, cap, what in (("backlash", BACKLASH_MAX, "a backlash"),
                            ("clearance1", CLEARANCE_MAX, "a bearing clearance"),
                            ("clearance2", CLEARANCE_MAX, "a bearing clearance")):  # fmt: skip
        v = float(si.get(name) or 0.0)
        if v > cap:
            out.append(f"`{name}` = {v:g} m is not {what} of a real gear pair (plausible: "
                       f"0 to {cap * 1e3:g} mm: was it given in mm or um?)")
    e = si.get("e_amp")
    big = float(np.max(np.asarray(e, dtype=float), initial=0.0)) if e is not None else 0.0
    backlash = float(si.get("backlash") or 0.0)
    if big > TE_MAX:
        out.append(f"`e_amp` = {big:g} m is not a transmission error of a real gear pair "
                   f"(plausible: 0 to {TE_MAX * 1e3:g} mm, real ones are 0.1-100 um: was it "
                   "given in um?)")
    elif backlash > 0 and big > TE_OVER_BACKLASH_MAX * backlash:
        out.append(f"`e_amp` = {big:g} m ({_um(big)}) is {big / backlash:.3g} times the "
                   f"backlash {backlash:g} m ({_um(backlash)}); plausible: up to "
                   f"{TE_OVER_BACKLASH_MAX:g} x the backlash, {TE_OVER_BACKLASH_MAX * backlash:g}"
                   " m (check the units of both)")
    k_h = si.get("k_h")
    if k_h and math.isfinite(F_mean) and abs(F_mean) / k_h > DEFLECTION_MAX:
        out.append(f"`T_mean` = {si['T_mean']:g} N m gives a static mesh deflection "
                   f"2 T_mean / (d_g1 k_h) = {abs(F_mean) / k_h:g} m (plausible: up to "
                   f"{DEFLECTION_MAX * 1e3:g} mm; real gears 5-50 um); check `T_mean`, "
                   "`d_g1` and `k_h`")
    return out


def check_plausible(si: dict, F_mean: float, strict: bool = True) -> None:
    """Refuse (``strict``) or warn about SI inputs outside the range of real gears.

    Raises
    ------
    ParameterError
        With ``strict=True``, for the first implausible input: its name, value, unit and
        plausible range.
    """
    problems = _problems(si, F_mean)
    if not problems:
        return
    if strict:
        raise ParameterError(f"{problems[0]}; pass strict=False to from_physical to build it "
                             "anyway.")
    for p in problems:
        warnings.warn(f"{p}.", ImplausibleInputWarning, stacklevel=3)
