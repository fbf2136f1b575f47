"""Involute gear geometry (ISO 21771) and mesh stiffness by ISO 6336-1:2019 method B.

:class:`GearPair` takes what a drawing gives (tooth numbers, normal module, face width,
pressure and helix angles, profile shifts, basic rack, materials) and derives the contact
ratios, the single stiffness c', the mesh stiffness c_gamma_alpha and the mesh stiffness
k_mesh in N/m that the dynamic models take (``GearRotorSystem.from_physical(k_h=...)``,
``MeshStiffness``).

Units: lengths in metres, angles in degrees, Young's moduli in Pa at the interface; c' and
c_gamma in N/(mm um), as ISO 6336-1 states them.

References
----------
ISO 6336-1:2019, Calculation of load capacity of spur and helical gears, Part 1, clause 9
(tooth stiffness parameters c' and c_gamma, method B), formulas (82) to (93).
ISO 21771:2007, Gears: cylindrical involute gears and gear pairs, concepts and geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ._validate import ParameterError, check_finite, check_int, check_range

__all__ = ["BasicRack", "GearPair", "ISO53_A", "E_STEEL", "involute"]

#: Young's modulus of the steel of ISO 6336-1's reference stiffness, E_st [Pa] (206 000 N/mm^2)
E_STEEL = 206e9
#: the coefficients C1..C9 of ISO 6336-1:2019 formula (83) (theoretical single stiffness of a
#: solid spur gear pair, q' in mm um / N)
C_COEFFICIENTS = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529,
                  0.00182)  # fmt: skip
#: the theoretical correction factor C_M of formula (82)
C_M = 0.8


def involute(alpha: float) -> float:
    """inv(alpha) = tan(alpha) - alpha, alpha in radians.

    See Also
    --------
    GearPair : uses it for the working pressure angle and the tip thickness.

    Examples
    --------
    >>> from geardyn.geometry import involute
    >>> round(involute(0.3490658503988659), 6)  # 20 degrees
    0.014904
    """
    return math.tan(alpha) - alpha


def _inverse_involute(value: float) -> float:
    """alpha with inv(alpha) = value (Newton from Cheng's start; value >= 0)."""
    a = (3.0 * value) ** (1.0 / 3.0) if value > 0 else 0.0
    for _ in range(50):
        f = math.tan(a) - a - value
        step = f / math.tan(a) ** 2 if a > 0 else 0.0
        a -= step
        if abs(step) < 1e-15:
            break
    return a


@dataclass(frozen=True)
class BasicRack:
    """Basic rack profile of the cutting tool, in units of the normal module.

    Attributes
    ----------
    addendum : float
        h_aP / m_n of the gear (the tool's dedendum), ISO 53: 1.0.
    dedendum : float
        h_fP / m_n of the gear (the tool's addendum), ISO 53 profile A: 1.25.
    root_radius : float
        rho_fP / m_n, ISO 53 profile A: 0.38.

    See Also
    --------
    GearPair : takes it as ``rack``.

    Examples
    --------
    >>> from geardyn.geometry import ISO53_A
    >>> ISO53_A.dedendum
    1.25
    """

    addendum: float = 1.0
    dedendum: float = 1.25
    root_radius: float = 0.38

    def __post_init__(self):
        check_range("rack.addendum", self.addendum, 0.5, 2.0)
        check_range("rack.dedendum", self.dedendum, 0.5, 2.5)
        check_range("rack.root_radius", self.root_radius, 0.0, 1.0)


#: ISO 53 basic rack profile A (h_aP = 1, h_fP = 1.25, rho_fP = 0.38)
ISO53_A = BasicRack()


@dataclass(frozen=True)
class GearPair:
    """A cylindrical involute gear pair from its drawing data, with ISO 6336-1 stiffness.

    Parameters
    ----------
    z1, z2 : int
        Tooth numbers of the pinion and the wheel (the ring's for ``internal=True``), >= 5.
    module : float
        Normal module m_n [m] (0.0002 to 0.1).
    face_width : float
        Common face width b [m], 0.1 mm to 2 m.
    pressure_angle : float
        Normal pressure angle alpha_n [deg], 10 to 35.
    helix_angle : float
        Helix angle beta [deg], 0 to 45 (0: spur).
    x1, x2 : float
        Profile shift coefficients; ISO 6336-1's formula (83) holds for -0.5 <= x1 + x2 <= 2.
    rack : BasicRack
        Basic rack profile (ISO 53 profile A by default).
    E1, E2 : float
        Young's moduli [Pa] (steel 206 GPa by default).
    nu1, nu2 : float
        Poisson's ratios (0.3). Method B's material correction scales c' by E / E_st with
        E = 2 E1 E2 / (E1 + E2); it is stated for nu = 0.3, so nu is checked and kept only.
    internal : bool
        An internal pair (z2 is the ring): z_n2 is infinite in formula (83) and the working
        centre distance is r2 - r1.
    density : float
        Density [kg/m^3] of both gears (7850), for :attr:`masses` and :attr:`inertias`.
    web_width, rim_thickness : float, optional
        Gear blank of the wheel: web width b_s [m] and rim thickness s_R [m] for the blank
        factor C_R of formula (86); None (default): solid discs, C_R = 1.

    Attributes
    ----------
    transverse_contact_ratio : float
        eps_alpha, from the tip and base circles and the working pressure angle.
    overlap_ratio : float
        eps_beta = b sin(beta) / (pi m_n).
    single_stiffness : float
        c' [N/(mm um)], formula (82): c'_th C_M C_R C_B cos(beta) (E / E_st).
    mesh_stiffness : float
        c_gamma_alpha [N/(mm um)], formula (93): c' (0.75 eps_alpha + 0.25).
    mesh_stiffness_beta : float
        c_gamma_beta = 0.85 c_gamma_alpha [N/(mm um)].
    k_mesh : float
        c_gamma_alpha times the face width [N/m].
    center_distance : float
        Working centre distance a_w [m].
    base_radii, reference_radii, tip_radii : tuple of float
        [m].
    masses, inertias : tuple of float
        Solid discs of the reference diameter and the face width [kg], [kg m^2].

    Raises
    ------
    ParameterError
        A field out of range (the message names it), undercut teeth (x below the limit
        x_min, with both numbers), pointed teeth (tip thickness <= 0), a transverse contact
        ratio below 1, or a profile shift sum outside formula (83)'s range.

    See Also
    --------
    MeshStiffness.rectangular : the form :meth:`mesh_stiffness_variation` returns.
    GearRotorSystem.from_physical : takes ``k_h=pair.k_mesh``.

    Notes
    -----
    The tip radii are r + m_n (h_aP + x) (no tip shortening); the load correction of c' for
    a line load below 100 N/mm (ISO 6336-1 clause 9.3.2) is not applied: c' is the value
    at or above that load.

    Examples
    --------
    python-gearbox's worked example (z 22/40, m 2.5 mm, b 34 mm, 20 deg, x = 0):

    >>> from geardyn.geometry import GearPair
    >>> g = GearPair(22, 40, 2.5e-3, 34e-3)
    >>> round(g.transverse_contact_ratio, 3), round(g.single_stiffness, 2)
    (1.647, 12.84)
    >>> round(g.mesh_stiffness, 2), f"{g.k_mesh:.3g}"
    (19.07, '6.48e+08')
    """

    z1: int
    z2: int
    module: float
    face_width: float
    pressure_angle: float = 20.0
    helix_angle: float = 0.0
    x1: float = 0.0
    x2: float = 0.0
    rack: BasicRack = ISO53_A
    E1: float = E_STEEL
    E2: float = E_STEEL
    nu1: float = 0.3
    nu2: float = 0.3
    internal: bool = False
    density: float = 7850.0
    web_width: float | None = None
    rim_thickness: float | None = None
    _derived: dict = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self):
        check_int("z1", self.z1, minimum=5)
        check_int("z2", self.z2, minimum=5)
        if self.internal and self.z2 <= self.z1:
            raise ParameterError(f"`z2` (the ring) must exceed `z1` = {self.z1} for an internal "
                                 f"pair (got {self.z2}).")  # fmt: skip
        check_range("module", self.module, 2e-4, 0.1, "in metres, e.g. 2.5e-3 for 2.5 mm")
        check_range("face_width", self.face_width, 1e-4, 2.0, "in metres, e.g. 34e-3 for 34 mm")
        check_range("pressure_angle", self.pressure_angle, 10.0, 35.0, "in degrees")
        check_range("helix_angle", self.helix_angle, 0.0, 45.0, "in degrees (0: spur)")
        check_range("x1", self.x1, -1.0, 2.0)
        check_range("x2", self.x2, -1.0, 2.0)
        if not isinstance(self.rack, BasicRack):
            raise ParameterError(f"`rack` must be a BasicRack (got {self.rack!r}).")
        for name in ("E1", "E2"):
            check_range(name, getattr(self, name), 1e9, 1e12, "in Pa, steel 206e9")
        for name in ("nu1", "nu2"):
            check_range(name, getattr(self, name), 0.0, 0.5)
        check_range("density", self.density, 100.0, 30000.0, "in kg/m^3, steel 7850")
        if not -0.5 <= self.x1 + self.x2 <= 2.0:
            raise ParameterError(
                f"`x1` + `x2` = {self.x1 + self.x2:g} is outside -0.5 <= x1 + x2 <= 2, the range "
                "of ISO 6336-1 formula (83) for the single stiffness.")
        if (self.web_width is None) != (self.rim_thickness is None):
            raise ParameterError("`web_width` and `rim_thickness` go together (the gear blank "
                                 "of formula (86)); give both or neither.")  # fmt: skip
        if self.web_width is not None:
            check_range("web_width", self.web_width, 0.2 * self.face_width,
                        1.2 * self.face_width, "metres, 0.2 b <= b_s <= 1.2 b (formula (86))")
            check_range("rim_thickness", self.rim_thickness, self.module, 1.0,
                        "metres, s_R >= m_n (formula (86))")  # fmt: skip
        object.__setattr__(self, "_derived", self._derive())

    # -- geometry (ISO 21771) --
    def _derive(self) -> dict:
        mn, b = self.module, self.face_width
        an, beta = math.radians(self.pressure_angle), math.radians(self.helix_angle)
        at = math.atan(math.tan(an) / math.cos(beta))
        mt = mn / math.cos(beta)
        z1, z2, x1, x2 = self.z1, self.z2, self.x1, self.x2
        r1, r2 = z1 * mt / 2, z2 * mt / 2
        rb1, rb2 = r1 * math.cos(at), r2 * math.cos(at)
        ha = self.rack.addendum * mn
        if self.internal:
            inv_w = involute(at) + 2 * math.tan(an) * (x2 - x1) / (z2 - z1)
            a = r2 - r1
            ra1, ra2 = r1 + ha + x1 * mn, r2 - ha + x2 * mn
        else:
            inv_w = involute(at) + 2 * math.tan(an) * (x1 + x2) / (z1 + z2)
            a = r1 + r2
            ra1, ra2 = r1 + ha + x1 * mn, r2 + ha + x2 * mn
        awt = _inverse_involute(inv_w)
        aw = a * math.cos(at) / math.cos(awt)
        for i, (z, x) in enumerate(((z1, x1), (z2, x2)), start=1):
            if self.internal and i == 2:
                continue
            x_min = (self.rack.dedendum - self.rack.root_radius * (1 - math.sin(an))
                     - z * math.sin(at) ** 2 / (2 * math.cos(beta)))  # fmt: skip
            if x < x_min - 1e-12:
                raise ParameterError(
                    f"gear {i} is undercut: `x{i}` = {x:g} is below x_min = {x_min:.4f} for "
                    f"z{i} = {z} (ISO 21771); raise `x{i}` or the tooth number.")
            r, ra = (r1, ra1) if i == 1 else (r2, ra2)
            rb = r * math.cos(at)
            aat = math.acos(rb / ra)
            s_at = 2 * ra * ((math.pi / 2 + 2 * x * math.tan(an)) / z + involute(at)
                             - involute(aat))  # fmt: skip
            if s_at <= 0:
                raise ParameterError(
                    f"gear {i} has pointed teeth: the tip thickness is {s_at * 1e3:.3g} mm "
                    f"<= 0 for z{i} = {z}, `x{i}` = {x:g}; lower `x{i}`.")
        g1 = math.sqrt(ra1**2 - rb1**2)
        g2 = math.sqrt(max(ra2**2 - rb2**2, 0.0))
        pbt = math.pi * mt * math.cos(at)
        if self.internal:
            eps_a = (g1 - g2 + aw * math.sin(awt)) / pbt
        else:
            eps_a = (g1 + g2 - aw * math.sin(awt)) / pbt
        if not eps_a >= 1.0:
            raise ParameterError(
                f"the transverse contact ratio eps_alpha = {eps_a:.4f} is below 1: the teeth "
                "lose contact; more teeth, a smaller pressure angle or a larger addendum.")
        eps_b = b * math.sin(beta) / (math.pi * mn)
        # -- ISO 6336-1 method B --
        beta_b = math.asin(math.sin(beta) * math.cos(an))
        zn1 = z1 / (math.cos(beta_b) ** 2 * math.cos(beta))
        zn2 = math.inf if self.internal else z2 / (math.cos(beta_b) ** 2 * math.cos(beta))
        C = C_COEFFICIENTS
        q = (C[0] + C[1] / zn1 + C[2] / zn2 + C[3] * x1 + C[4] * x1 / zn1 + C[5] * x2
             + C[6] * x2 / zn2 + C[7] * x1**2 + C[8] * x2**2)  # fmt: skip
        c_th = 1.0 / q
        # C_B, formula (88): the basic rack, alpha_Pn in DEGREES
        c_b = (1 + 0.5 * (1.2 - self.rack.dedendum)) * (1 - 0.02 * (20.0 - self.pressure_angle))
        if self.web_width is None or self.rim_thickness is None:
            c_r = 1.0
        else:  # formula (86)
            c_r = 1 + math.log(self.web_width / b) / (5 * math.exp(self.rim_thickness / (5 * mn)))
        e = 2 * self.E1 * self.E2 / (self.E1 + self.E2)
        c1 = c_th * C_M * c_r * c_b * math.cos(beta) * (e / E_STEEL)
        c_ga = c1 * (0.75 * eps_a + 0.25)
        m1 = self.density * math.pi * r1**2 * b
        m2 = self.density * math.pi * r2**2 * b
        return dict(
            alpha_t=at, alpha_wt=awt, aw=aw, radii=(r1, r2), base=(rb1, rb2), tip=(ra1, ra2),
            eps_a=eps_a, eps_b=eps_b, zn=(zn1, zn2), q=q, c_th=c_th, C_B=c_b, C_R=c_r,
            c1=c1, c_ga=c_ga, masses=(m1, m2), inertias=(m1 * r1**2 / 2, m2 * r2**2 / 2),
        )  # fmt: skip

    @property
    def transverse_contact_ratio(self) -> float:
        return self._derived["eps_a"]

    @property
    def overlap_ratio(self) -> float:
        return self._derived["eps_b"]

    @property
    def total_contact_ratio(self) -> float:
        """eps_gamma = eps_alpha + eps_beta."""
        return self._derived["eps_a"] + self._derived["eps_b"]

    @property
    def virtual_teeth(self) -> tuple:
        """z_n1, z_n2 = z / (cos^2 beta_b cos beta) (inf for an internal ring)."""
        return self._derived["zn"]

    @property
    def C_B(self) -> float:
        """Basic rack factor, formula (88)."""
        return self._derived["C_B"]

    @property
    def C_R(self) -> float:
        """Gear blank factor, formula (86) (1 for solid discs)."""
        return self._derived["C_R"]

    @property
    def C_M(self) -> float:
        """Theoretical correction factor, 0.8."""
        return C_M

    @property
    def theoretical_single_stiffness(self) -> float:
        """c'_th = 1 / q' [N/(mm um)], formula (83)."""
        return self._derived["c_th"]

    @property
    def single_stiffness(self) -> float:
        return self._derived["c1"]

    @property
    def mesh_stiffness(self) -> float:
        return self._derived["c_ga"]

    @property
    def mesh_stiffness_beta(self) -> float:
        return 0.85 * self._derived["c_ga"]

    @property
    def k_mesh(self) -> float:
        # N/(mm um) * mm = N/um = 1e6 N/m; b [m] = 1e3 mm
        return self._derived["c_ga"] * self.face_width * 1e9

    @property
    def center_distance(self) -> float:
        return self._derived["aw"]

    @property
    def working_pressure_angle(self) -> float:
        """alpha_wt [deg]."""
        return math.degrees(self._derived["alpha_wt"])

    @property
    def base_radii(self) -> tuple:
        return self._derived["base"]

    @property
    def reference_radii(self) -> tuple:
        return self._derived["radii"]

    @property
    def tip_radii(self) -> tuple:
        return self._derived["tip"]

    @property
    def masses(self) -> tuple:
        return self._derived["masses"]

    @property
    def inertias(self) -> tuple:
        return self._derived["inertias"]

    def mesh_stiffness_variation(self, phase: float = 0.0):
        """The single / double contact alternation of this pair as a rectangular
        :class:`~geardyn.MeshStiffness` of contact ratio eps_alpha and mean :attr:`k_mesh`.

        The single-contact level is one pair's stiffness c' b; the double-contact level is
        chosen so that the mean over a mesh cycle is c_gamma_alpha b, ISO's mean mesh
        stiffness: k_double = (c_gamma_alpha - c' (2 - eps_alpha)) b / (eps_alpha - 1), which is
        less than twice c' b (ISO's 0.75 eps_alpha + 0.25 is below eps_alpha: a pair is less
        stiff near the tip and the root than c' states). The normalised amplitude is
        (k_double - k_single) / k_mesh.

        Parameters
        ----------
        phase : float
            In mesh cycles (see :meth:`MeshStiffness.rectangular`).

        Returns
        -------
        MeshStiffness

        Raises
        ------
        ParameterError
            Where eps_alpha is not in the rectangular form's [1.001, 1.999] (a high contact
            ratio pair has two and three pairs in contact).

        See Also
        --------
        MeshStiffness.rectangular : the form.

        Examples
        --------
        >>> from geardyn.geometry import GearPair
        >>> k = GearPair(22, 40, 2.5e-3, 34e-3).mesh_stiffness_variation()
        >>> round(k.contact_ratio, 3), round(k.minimum(), 3)
        (1.647, 0.673)
        """
        from .model.stiffness import MeshStiffness

        eps = self.transverse_contact_ratio
        if not 1.001 <= eps <= 1.999:
            raise ParameterError(
                f"the transverse contact ratio eps_alpha = {eps:.4f} is outside [1.001, 1.999] "
                "of the rectangular mesh stiffness (single and double contact); give the "
                "mesh stiffness variation as MeshStiffness.fourier(...) instead.")
        ks, km = self.single_stiffness, self.mesh_stiffness
        kd = (km - ks * (2.0 - eps)) / (eps - 1.0)
        return MeshStiffness.rectangular(eps, (kd - ks) / km, phase=check_finite("phase", phase))

    def __repr__(self):
        return (f"GearPair(z1={self.z1}, z2={self.z2}, module={self.module:g}, "
                f"face_width={self.face_width:g}, pressure_angle={self.pressure_angle:g}, "
                f"helix_angle={self.helix_angle:g}, x1={self.x1:g}, x2={self.x2:g}"
                f"{', internal=True' if self.internal else ''})")  # fmt: skip

