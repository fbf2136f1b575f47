"""Linear modes of a :class:`~geardyn.LumpedSystem`, with the modal energy of each element.

The linearised system holds each element in contact (its law replaced by its unit slope,
``f(u) = u``, the corresponding linear model of section 3 of Kahraman & Singh (1991)) or
open (no force), by choice::

    K_total = K + sum_e s_e k_e d_e b_e^T,     s_e = 1 (in contact) or 0 (open)

and K_total psi = omega^2 M psi is solved with :func:`scipy.linalg.eigh` when K_total is
symmetric (every element direction equal to its row), else with :func:`scipy.linalg.eig`
and the left vectors the asymmetry requires (as :func:`geardyn.linear_modes`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .._validate import GeardynError, ParameterError, _brief
from ..model.lumped import LumpedSystem

__all__ = ["LumpedModes", "lumped_modes", "stiffness_matrix", "RIGID_TOL"]

#: an eigenvalue omega^2 below RIGID_TOL times the largest |omega^2| is a rigid-body mode
RIGID_TOL = 1e-10


@dataclass(frozen=True)
class LumpedModes:
    """Undamped modes of a lumped system linearised with its elements closed or open.

    Attributes
    ----------
    frequencies : ndarray, shape (n,)
        Natural frequencies (rad per unit time: the system's units), ascending; rigid-body
        modes are 0.
    shapes : ndarray, shape (n, n)
        Right eigenvectors (columns), each scaled so its largest component is +1.
    left : ndarray, shape (n, n)
        Left eigenvectors phi_r with phi_r^T M psi_s = delta_rs.
    energy : ndarray, shape (n, m + 1)
        Share of the modal strain energy of each element (columns ``energy_names``: the
        elements, then ``"K"`` for the linear part); each row sums to one; zeros for a
        rigid-body mode.
    energy_names : tuple of str
    contact : tuple of bool
        Per element: True in contact, False open.
    rigid : ndarray of bool, shape (n,)
        The rigid-body modes (``omega^2 <= RIGID_TOL max |omega^2|``).
    dofs : tuple of str
    units : {"dimensionless", "SI"}
        The system's units: frequencies in units of its time scale (omega_n for the
        paper's dimensionless systems), or rad/s for "SI".
    hz_per_unit : float or None
        Hz of a unit frequency: 1 / (2 pi) for "SI", omega_n / (2 pi) for a dimensionless
        system with a physical scale, None otherwise.

    See Also
    --------
    lumped_modes : computes it.
    LumpedSystem : the system.

    Notes
    -----
    The share of element e in mode r is s_e k_e (phi_r . d_e)(b_e . psi_r) / omega_r^2 and
    that of K is phi_r^T K psi_r / omega_r^2 (phi_r^T K_total psi_r = omega_r^2). For a
    symmetric system phi_r is psi_r M-normalised and these are the strain energies
    k_e (b_e . psi_r)^2 / 2 over the mode's total; with non-symmetric directions they are
    the bi-orthogonal generalisation (they still sum to one, but may leave [0, 1]).

    Examples
    --------
    >>> import geardyn as gd
    >>> from geardyn.linear import lumped_modes
    >>> m = lumped_modes(gd.LumpedSystem.from_system(gd.preset("fig17")))
    >>> m.energy_names, m.energy.sum(axis=1).round(12).tolist()
    (('bearing1', 'bearing2', 'mesh', 'K'), [1.0, 1.0, 1.0])
    """

    frequencies: np.ndarray
    shapes: np.ndarray
    left: np.ndarray
    energy: np.ndarray
    energy_names: tuple
    contact: tuple
    rigid: np.ndarray
    dofs: tuple
    units: str = "dimensionless"
    hz_per_unit: float | None = None

    @property
    def frequencies_hz(self) -> np.ndarray:
        """The natural frequencies in Hz (needs ``hz_per_unit``: an SI system, or a
        dimensionless one with a physical scale)."""
        if self.hz_per_unit is None:
            raise ParameterError("the frequencies in Hz need a system in SI units "
                                 "(units='SI') or a physical scale (scale=PhysicalScale(...)).")
        return self.frequencies * self.hz_per_unit

    def to_dict(self) -> dict:
        """Plain lists: coordinates, frequencies, shapes (one list per mode), energy shares."""
        return {"dofs": list(self.dofs), "frequencies": self.frequencies.tolist(),
                "shapes": self.shapes.T.tolist(), "energy_names": list(self.energy_names),
                "energy": self.energy.tolist(), "contact": list(self.contact),
                "units": self.units}  # fmt: skip

    def energy_of(self, name: str) -> np.ndarray:
        """The energy share of element ``name`` (or ``"K"``) in every mode, shape (n,)."""
        if name not in self.energy_names:
            raise ParameterError(f"`name` must be one of {', '.join(self.energy_names)} "
                                 f"(got {_brief(name)}).")  # fmt: skip
        return self.energy[:, self.energy_names.index(name)]


def _contact(system: LumpedSystem, contact) -> tuple:
    """Per element True (in contact) / False (open); elements without a clearance stay."""
    can_open = [c.zones > 1 for c in system.elements]
    names = system.element_names
    if isinstance(contact, str):
        if contact not in ("closed", "open"):
            raise ParameterError(f"`contact` must be 'closed', 'open', a sequence of bools or a "
                                 f"mapping of element names to bools (got {contact!r}).")
        return tuple(contact == "closed" or not o for o in can_open)
    if isinstance(contact, dict):
        for key in contact:
            if key not in names:
                raise ParameterError(f"`contact` names an unknown element {key!r}; the "
                                     f"elements are {', '.join(names)}.")  # fmt: skip
        flags = [contact.get(nm, True) for nm in names]
    else:
        flags = list(contact)
        if len(flags) != len(names):
            raise ParameterError(f"`contact` must hold one bool per element ({len(names)}) "
                                 f"(got {len(flags)}).")  # fmt: skip
    for nm, v, o in zip(names, flags, can_open):
        if not isinstance(v, (bool, np.bool_)):
            raise ParameterError(f"`contact[{nm!r}]` must be True or False (got {_brief(v)}).")
        if not v and not o:
            law = system.elements[names.index(nm)].law_name()
            raise ParameterError(f"element {nm!r} has no clearance and cannot be open "
                                 f"(contact[{nm!r}] = False); its law is {law}.")
    return tuple(bool(v) for v in flags)


def stiffness_matrix(system: LumpedSystem, contact="closed") -> np.ndarray:
    """K_total = K + sum_e s_e k_e d_e b_e^T of the linearised system (n x n).

    See Also
    --------
    lumped_modes : its modes.

    Examples
    --------
    >>> import geardyn as gd
    >>> from geardyn.linear.lumped_modes import stiffness_matrix
    >>> s = gd.LumpedSystem.from_system(gd.preset("fig17"))
    >>> stiffness_matrix(s, "open").diagonal().tolist()
    [5.0, 5.0, 0.0]
    """
    flags = _contact(system, contact)
    K = np.array(system.K, dtype=float)
    for c, on in zip(system.elements, flags):
        if on:
            K += c.stiffness * np.outer(c.direction, c.row)
    return K


def lumped_modes(system: LumpedSystem, *, contact="closed") -> LumpedModes:
    """Natural frequencies, mode shapes and modal energy per element of a lumped system.

    Parameters
    ----------
    system : LumpedSystem
    contact : "closed", "open", sequence of bool or dict
        Which elements are in contact: "closed" (default) all, as the corresponding linear
        model (f(u) = u, unit slope times k_e; the mean of a time-varying stiffness);
        "open" every element with a clearance open (elements without one stay); or one
        bool per element (a sequence in element order, or a mapping of names, missing
        names in contact).

    Returns
    -------
    LumpedModes

    Raises
    ------
    ParameterError
        For a bad ``contact``.
    GeardynError
        When the linearised system has complex or negative eigenvalues (a non-symmetric
        system can flutter; a negative stiffness buckles).

    See Also
    --------
    LumpedModes : the result.
    linear_modes : the paper's system (the same frequencies for
        ``LumpedSystem.from_system(system)``).

    Examples
    --------
    >>> import geardyn as gd
    >>> from geardyn.linear import lumped_modes
    >>> s = gd.LumpedSystem.from_system(gd.preset("fig17"))
    >>> lumped_modes(s).frequencies.round(4).tolist()
    [0.758, 1.118, 1.4749]
    >>> m = lumped_modes(s, contact="open")  # backlash open: a rigid-body gear rotation
    >>> m.frequencies.round(4).tolist(), m.rigid.tolist()
    ([0.0, 1.118, 1.118], [True, False, False])
    """
    if not isinstance(system, LumpedSystem):
        raise ParameterError(f"`system` must be a LumpedSystem (got {_brief(system)}).")
    flags = _contact(system, contact)
    M = np.asarray(system.M)
    K = stiffness_matrix(system, flags)
    w2, vl, vr = _eig(K, M)
    top = float(np.max(np.abs(w2))) if w2.size else 0.0
    rigid = np.abs(w2) <= RIGID_TOL * top if top > 0 else np.ones(w2.size, dtype=bool)
    if np.any((w2 < 0) & ~rigid):
        raise GeardynError(f"the linearised system has a negative eigenvalue omega^2 = "
                           f"{float(w2.min()):.4g} (a negative stiffness); no modes.")  # fmt: skip
    w2 = np.where(rigid, 0.0, w2)
    for r in range(w2.size):  # right vectors: max component +1; left: phi^T M psi = 1
        j = int(np.argmax(np.abs(vr[:, r])))
        vr[:, r] /= vr[j, r]
        vl[:, r] /= vl[:, r] @ M @ vr[:, r]
    energy = _energy(system, flags, vl, vr, rigid)
    return LumpedModes(
        frequencies=np.sqrt(w2), shapes=vr, left=vl, energy=energy,
        energy_names=system.element_names + ("K",), contact=flags, rigid=rigid,
        dofs=system.dof_names, units=system.units, hz_per_unit=_hz_per_unit(system),
    )  # fmt: skip


def _hz_per_unit(system: LumpedSystem) -> float | None:
    if system.units == "SI":
        return 1.0 / (2.0 * math.pi)
    w_n = None if system.scale is None else system.scale.omega_n
    return None if w_n is None else float(w_n) / (2.0 * math.pi)


def _eig(K: np.ndarray, M: np.ndarray):
    """Sorted real eigenvalues, left and right vectors of K psi = w2 M psi."""
    if np.array_equal(K, K.T):
        w2, v = sla.eigh(K, M)
        return w2, v.copy(), v.copy()
    w2c, vl, vr = sla.eig(K, M, left=True, right=True)
    scale = max(float(np.max(np.abs(w2c))), 1e-300)
    if np.max(np.abs(w2c.imag)) > 1e-9 * scale:
        raise GeardynError(f"the linearised system has complex eigenvalues omega^2 (e.g. "
                           f"{w2c[np.argmax(np.abs(w2c.imag))]:.4g}): its non-symmetric "
                           "element directions make it flutter; no real modes.")  # fmt: skip
    order = np.argsort(w2c.real)
    return w2c.real[order], vl[:, order].real.copy(), vr[:, order].real.copy()


def _energy(system, flags, vl, vr, rigid) -> np.ndarray:
    n, m = vr.shape[1], system.n_elements
    out = np.zeros((n, m + 1))
    for r in range(n):
        if rigid[r]:
            continue
        phi, psi = vl[:, r], vr[:, r]
        terms = [c.stiffness * (phi @ np.asarray(c.direction)) * (np.asarray(c.row) @ psi)
                 if on else 0.0 for c, on in zip(system.elements, flags)]  # fmt: skip
        terms.append(float(phi @ system.K @ psi))
        out[r] = np.array(terms) / sum(terms)
    return out
