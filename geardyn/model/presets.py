"""Named parameter sets of the paper: Table 1, the figures of sections 4-5, Munro's rig.

``preset(name)`` returns the :class:`GearRotorSystem`; ``presets()`` the registry of
:class:`Preset` records with the paper's caption, statement and frequency range.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .._validate import ParameterError
from .scale import PhysicalScale
from .system import GearRotorSystem

__all__ = ["Preset", "preset", "presets"]

# Section 3 / 5.3 physical system: m_gi = 1 kg, I_gi = 0.0008 kg m^2, d_gi = 0.08 m,
# k_h = 2e8 N/m  ->  m_c1 = 0.25 kg, kappa_i3 = 0.25, kappa_ii = 0.25 k-hat.
_M_G, _I_G, _D_G, _K_H = 1.0, 0.0008, 0.08, 2e8
_M_C1 = 1.0 / (2 * _D_G**2 / (4 * _I_G))
_DAMPING = dict(zeta11=0.01, zeta22=0.01, zeta13=0.0125, zeta23=0.0125, zeta33=0.05)


def _paper_scale(b_c: float | None, k_hat: float) -> PhysicalScale:
    w_n = (_K_H / _M_C1) ** 0.5
    c_h = 2 * 0.05 * _M_C1 * w_n
    c_b = 2 * 0.01 * _M_G * w_n
    return PhysicalScale(
        b_c=b_c, k_h=_K_H, omega_n=w_n, m_c1=_M_C1, m_g1=_M_G, m_g2=_M_G,
        k_b1=k_hat * _K_H, k_b2=k_hat * _K_H, c_h=c_h, c_b1=c_b, c_b2=c_b,
    )  # fmt: skip


@dataclass(frozen=True)
class Preset:
    """A parameter set of the paper."""

    name: str
    system: GearRotorSystem
    description: str
    statement: str = ""
    figure: str = ""
    omega_range: tuple = (0.1, 2.0)
    observables: tuple = ("p",)
    extra: dict = field(default_factory=dict)


def _k(k_hat: float, **kw) -> dict:
    return dict(kappa11=0.25 * k_hat, kappa22=0.25 * k_hat, kappa13=0.25, kappa23=0.25, **kw)


_REGISTRY: dict[str, Preset] = {}


def _add(name, description, statement="", figure="", omega_range=(0.1, 2.0),
         observables=("p",), scale=None, **params):  # fmt: skip
    system = GearRotorSystem(
        name=name, description=description, statement=statement, scale=scale, **params
    )
    _REGISTRY[name] = Preset(
        name, system, description, statement, figure, tuple(omega_range), tuple(observables)
    )


for _kh, _w in ((1, "0.396 / 0.500 / 1.262"), (5, "0.758 / 1.118 / 1.475"),
                (10, "0.880 / 1.581 / 1.796")):  # fmt: skip
    _add(
        f"table1-k{_kh}",
        f"Table 1 linear 3-DOF system, k-hat = {_kh} (m_g = 1 kg, I_g = 0.0008 kg m^2, "
        "d_g = 0.08 m, k_h = 2e8 N/m)",
        f"3-DOF natural frequencies omega_I / omega_II / omega_III = {_w} (FEM values "
        "slightly higher); omega_II is purely transverse.",
        figure="Table 1",
        scale=_paper_scale(None, _kh),
        **_k(_kh),
        **_DAMPING,
    )

_add(
    "fig17",
    "Fig. 17: period-doubling route to chaos, 3-DOF, backlash only, k-hat = 5",
    "With zero initial conditions: period-one at Omega_h = 1.5, period-two at 1.48, "
    "period-four at 1.44, period-eight at 1.402, chaos at 1.40.",
    figure="Fig. 17",
    omega_range=(1.35, 1.55),
    observables=("p", "y_g1"),
    scale=_paper_scale(1e-4, 5),
    Fm=0.1, Fah=0.05, bh=1.0,
    **_k(5),
    **_DAMPING,
)  # fmt: skip


def presets() -> dict[str, Preset]:
    """All presets by name, in the paper's order."""
    return dict(_REGISTRY)


def preset(name: str) -> GearRotorSystem:
    """The system of a named paper parameter set (see :func:`presets` for the list)."""
    try:
        return _REGISTRY[name].system
    except KeyError:
        raise ParameterError(
            f"unknown preset {name!r}; available: {', '.join(_REGISTRY)} "
            "(`geardyn presets` lists them with descriptions)."
        ) from None
