r"""Involute gear-pair geometry: radii, working pressure angle, contact ratio, base pitch, mesh period,
and the equivalent (Tredgold) spur/helical pair of a bevel pair.

Lengths are in mm and angles in degrees at the interface (what gear drawings give); the
properties are in mm and radians. For a pair with normal module :math:`m_n`, normal pressure
angle :math:`\alpha_n`, helix angle :math:`\beta`, profile shifts :math:`x_1, x_2` and the
basic rack's addendum :math:`h_{aP} = h_a^* m_n` and dedendum :math:`h_{fP} = h_f^* m_n`:

.. math::
    m_t = m_n/\cos\beta,\quad \tan\alpha_t = \tan\alpha_n/\cos\beta,\quad r_i = z_i m_t/2,
    \quad r_{bi} = r_i\cos\alpha_t,\\
    \operatorname{inv}\alpha_{wt} = \operatorname{inv}\alpha_t
        + 2\tan\alpha_n\,(x_1 + x_2)/(z_1 + z_2),\quad
    a_w = (r_{b1} + r_{b2})/\cos\alpha_{wt},\\
    r_{ai} = r_i + m_n(h_a^* + x_i),\quad r_{fi} = r_i - m_n(h_f^* - x_i),\quad
    p_{bt} = \pi m_t\cos\alpha_t,\\
    \varepsilon_\alpha = \frac{\sqrt{r_{a1}^2 - r_{b1}^2} + \sqrt{r_{a2}^2 - r_{b2}^2}
        - a_w\sin\alpha_{wt}}{p_{bt}},\quad
    \varepsilon_\beta = \frac{b\sin\beta}{\pi m_n},

with :math:`\operatorname{inv}\alpha = \tan\alpha - \alpha`. The tip radii are not shortened
for the reduced tip clearance of shifted pairs (no tip-shortening factor). The mesh period at
pinion speed :math:`n_1` (rpm) is :math:`T_m = 60/(z_1 n_1)`.
"""

import math
from dataclasses import dataclass
from typing import Any

from gearctl.errors import InputError
from gearctl.results import Result

SPEED_UNITS = {"rad/s": 1.0, "rpm": 2 * math.pi / 60, "Hz": 2 * math.pi}


def involute(alpha: float) -> float:
    """The involute function :math:`\\operatorname{inv}\\alpha = \\tan\\alpha - \\alpha`.

    Parameters
    ----------
    alpha : float
        Angle, rad.

    Returns
    -------
    float
        :math:`\\operatorname{inv}\\alpha`.
    """
    return math.tan(alpha) - alpha


def inverse_involute(value: float) -> float:
    """The angle whose involute function is ``value`` (Newton iteration, converged to 1e-15).

    Parameters
    ----------
    value : float
        :math:`\\operatorname{inv}\\alpha \\ge 0`.

    Returns
    -------
    float
        :math:`\\alpha`, rad.

    Raises
    ------
    InputError
        When ``value`` is negative.
    """
    if value < 0:
        raise InputError(
            f"inverse involute of a negative value {value!r}: the profile shifts are too negative"
        )
    alpha = (3 * value) ** (1 / 3) if value < 0.5 else 1.2  # inv(a) ~ a^3/3 near 0
    for _ in range(60):
        step = (involute(alpha) - value) / math.tan(alpha) ** 2  # d inv/d alpha = tan^2 alpha
        alpha -= step
        if abs(step) < 1e-15:
            break
    return alpha


MAX_TEETH = 1e5
"""Upper bound (exclusive) of the numbers of teeth."""
MAX_SIZE_MM = 1e5
"""Upper bound (exclusive) of the module and the face width, mm."""


def _number(name, value, low=None, high=None, strict=True):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: {value!r} is not a number") from None
    if not math.isfinite(v):
        raise InputError(f"{name}: {value!r} is not a finite number")
    if low is not None and (v <= low if strict else v < low):
        raise InputError(f"{name}: must be {'>' if strict else '>='} {low:g}, got {v:g}")
    if high is not None and v >= high:
        raise InputError(f"{name}: must be < {high:g}, got {v:g}")
    return v


def per_gear(value: Any, name: str) -> tuple[float, float]:
    """One positive value per gear (pinion, gear) from one value or a pair.

    Parameters
    ----------
    value : float or (float, float)
        One value for both gears, or one per gear.
    name : str
        The argument's name, for the error message.

    Returns
    -------
    (float, float)
        The pinion's and the gear's value.

    Raises
    ------
    InputError
        When not one or two finite positive numbers.
    """
    v = value if isinstance(value, (tuple, list)) else (value, value)
    if len(v) != 2:
        raise InputError(f"{name}: give one value or one per gear")
    out = tuple(float(x) for x in v)
    if not all(math.isfinite(x) and x > 0 for x in out):
        raise InputError(f"{name}: must be positive, got {value!r}")
    return out


@dataclass(frozen=True)
class GearPair(Result):
    """An external involute gear pair (pinion 1 drives gear 2).

    Parameters
    ----------
    z1, z2 : float
        Numbers of teeth (virtual, non-integer, for the equivalent pair of a bevel pair).
    module : float
        Normal module :math:`m_n`, mm.
    face_width : float
        Common face width :math:`b`, mm.
    pressure_angle, helix_angle : float
        Normal pressure angle :math:`\\alpha_n` and reference helix angle :math:`\\beta`, degrees.
    x1, x2 : float
        Profile shift coefficients.
    addendum, dedendum : float
        Basic rack addendum :math:`h_a^*` and dedendum :math:`h_f^*` over :math:`m_n` (1 and 1.25).
    rack_tip_radius : float, optional
        Basic rack tip (root fillet) radius :math:`\\rho_{fP}/m_n`; default
        :math:`(h_f^* - h_a^*)/(1 - \\sin\\alpha_n)`, the largest that fits the clearance (0.38).
    """

    z1: float
    z2: float
    module: float
    face_width: float
    pressure_angle: float = 20.0
    helix_angle: float = 0.0
    x1: float = 0.0
    x2: float = 0.0
    addendum: float = 1.0
    dedendum: float = 1.25
    rack_tip_radius: float = None

    def __post_init__(self):
        for name, low, high in (
            ("z1", 4, MAX_TEETH),
            ("z2", 4, MAX_TEETH),
            ("module", 0, MAX_SIZE_MM),
            ("face_width", 0, MAX_SIZE_MM),
        ):  # the upper bounds keep the radii's squares finite (1e300 overflowed)
            object.__setattr__(self, name, _number(name, getattr(self, name), low, high))
        object.__setattr__(
            self, "pressure_angle", _number("pressure_angle", self.pressure_angle, 5, 45)
        )
        beta = _number("helix_angle", self.helix_angle)
        if not abs(beta) < 60:
            raise InputError(f"helix_angle: must lie in (-60, 60) degrees, got {beta:g}")
        object.__setattr__(self, "helix_angle", beta)
        for name in ("x1", "x2"):
            v = _number(name, getattr(self, name))
            if not -1.5 <= v <= 2.5:
                raise InputError(f"{name}: profile shift {v:g} outside [-1.5, 2.5]")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "addendum", _number("addendum", self.addendum, 0))
        object.__setattr__(self, "dedendum", _number("dedendum", self.dedendum, self.addendum))
        rho = self.rack_tip_radius
        if rho is None:
            rho = (self.dedendum - self.addendum) / (1 - math.sin(self.alpha_n))
        object.__setattr__(
            self, "rack_tip_radius", _number("rack_tip_radius", rho, 0, strict=False)
        )
        for i in (1, 2):
            if self.root_radius(i) <= 0:
                raise InputError(
                    f"z{i}: the root circle radius is not positive; check the teeth and the shift"
                )
        if self.contact_ratio < 1:
            raise InputError(
                f"the transverse contact ratio is {self.contact_ratio:.4f} < 1: the pair does not "
                "mesh continuously; check the teeth numbers, addendum and profile shifts"
            )
        if self.path_start <= 0:
            raise InputError(
                "the gear tip reaches below the pinion base circle (interference); "
                "use more pinion teeth or a positive pinion shift x1"
            )

    # -- angles and radii (mm, radians) -------------------------------------------------
    @property
    def alpha_n(self):
        return math.radians(self.pressure_angle)

    @property
    def beta(self):
        return math.radians(self.helix_angle)

    @property
    def alpha_t(self):
        """Transverse pressure angle at the reference circle."""
        return math.atan(math.tan(self.alpha_n) / math.cos(self.beta))

    @property
    def beta_b(self):
        """Base helix angle, :math:`\\sin\\beta_b = \\sin\\beta\\cos\\alpha_n`."""
        return math.asin(math.sin(self.beta) * math.cos(self.alpha_n))

    @property
    def transverse_module(self):
        return self.module / math.cos(self.beta)

    def teeth(self, i: int) -> float:
        """The number of teeth :math:`z_i`.

        Parameters
        ----------
        i : {1, 2}
            Pinion (1) or gear (2).

        Returns
        -------
        float
            The value.
        """
        return self.z1 if i == 1 else self.z2

    def shift(self, i: int) -> float:
        """The profile shift coefficient :math:`x_i`.

        Parameters
        ----------
        i : {1, 2}
            Pinion (1) or gear (2).

        Returns
        -------
        float
            The value.
        """
        return self.x1 if i == 1 else self.x2

    def pitch_radius(self, i: int) -> float:
        """Reference (pitch) radius :math:`r_i = z_i m_t/2`, mm.

        Parameters
        ----------
        i : {1, 2}
            Pinion (1) or gear (2).

        Returns
        -------
        float
            The value.
        """
        return self.teeth(i) * self.transverse_module / 2

    def base_radius(self, i: int) -> float:
        """Base radius :math:`r_{bi} = r_i\\cos\\alpha_t`, mm.

        Parameters
        ----------
        i : {1, 2}
            Pinion (1) or gear (2).

        Returns
        -------
        float
            The value.
        """
        return self.pitch_radius(i) * math.cos(self.alpha_t)

    def tip_radius(self, i: int) -> float:
        """Tip radius :math:`r_{ai} = r_i + m_n(h_a^* + x_i)`, mm.

        Parameters
        ----------
        i : {1, 2}
            Pinion (1) or gear (2).

        Returns
        -------
        float
            The value.
        """
        return self.pitch_radius(i) + self.module * (self.addendum + self.shift(i))

    def root_radius(self, i: int) -> float:
        """Root radius :math:`r_{fi} = r_i - m_n(h_f^* - x_i)`, mm.

        Parameters
        ----------
        i : {1, 2}
            Pinion (1) or gear (2).

        Returns
        -------
        float
            The value.
        """
        return self.pitch_radius(i) - self.module * (self.dedendum - self.shift(i))

    def base_half_angle(self, i: int) -> float:
        """Half the angular tooth thickness at the base circle,
        :math:`\\pi/(2z) + \\operatorname{inv}\\alpha_t + 2x\\tan\\alpha_n/z`.

        Parameters
        ----------
        i : {1, 2}
            Pinion (1) or gear (2).

        Returns
        -------
        float
            The angle, rad.
        """
        z = self.teeth(i)
        return (
            math.pi / (2 * z)
            + involute(self.alpha_t)
            + 2 * self.shift(i) * math.tan(self.alpha_n) / z
        )

    def root_half_angle(self, i: int) -> float:
        """Half the angular tooth thickness where the fillet meets the root circle, for a gear cut by
        the basic rack: :math:`\\theta_f = [\\pi/2 + 2(h_f^* - \\rho^*)\\tan\\alpha_n + 2\\rho^*/\\cos\\alpha_n]/z`
        (the rack's tip flat, rolled on the reference circle, cuts the root arc; independent of x).

        Parameters
        ----------
        i : {1, 2}
            Pinion (1) or gear (2).

        Returns
        -------
        float
            The angle :math:`\\theta_f`, rad.
        """
        rho, a = self.rack_tip_radius, self.alpha_n
        theta = (
            math.pi / 2 + 2 * (self.dedendum - rho) * math.tan(a) + 2 * rho / math.cos(a)
        ) / self.teeth(i)
        return min(theta, math.pi / self.teeth(i))  # a fully rounded rack tip: the two fillets meet

    def undercut(self, i: int) -> bool:
        r"""Whether the rack cutter undercuts tooth ``i``: the end of its straight flank, at
        :math:`h_f^* - \rho^*(1 - \sin\alpha_n)` below its reference line, passes below the interference
        point, :math:`h_f^* - \rho^*(1 - \sin\alpha_n) - x > z_n\sin^2\alpha_n/2` (spur: z < 17 at 20 deg).

        Parameters
        ----------
        i : {1, 2}
            Pinion (1) or gear (2).

        Returns
        -------
        bool
            True when the tooth is undercut.
        """
        a = self.alpha_n
        zn = self.teeth(i) / (math.cos(self.beta_b) ** 2 * math.cos(self.beta))
        return (
            self.dedendum - self.rack_tip_radius * (1 - math.sin(a)) - self.shift(i)
            > zn * math.sin(a) ** 2 / 2
        )

    @property
    def working_pressure_angle(self):
        """Transverse working pressure angle :math:`\\alpha_{wt}` (zero-backlash centre distance)."""
        inv_w = involute(self.alpha_t) + 2 * math.tan(self.alpha_n) * (self.x1 + self.x2) / (
            self.z1 + self.z2
        )
        return inverse_involute(inv_w)

    @property
    def centre_distance(self):
        return (self.base_radius(1) + self.base_radius(2)) / math.cos(self.working_pressure_angle)

    @property
    def base_pitch(self):
        """Transverse base pitch :math:`p_{bt} = \\pi m_t\\cos\\alpha_t` (mm)."""
        return math.pi * self.transverse_module * math.cos(self.alpha_t)

    # -- path of contact, measured along the line of action from the pinion's tangent point T1 --
    @property
    def line_of_action(self):
        """Length :math:`T_1T_2 = a_w\\sin\\alpha_{wt}` between the base tangent points (mm)."""
        return self.centre_distance * math.sin(self.working_pressure_angle)

    @property
    def path_start(self):
        """Start of contact A (pinion root, gear tip): :math:`T_1T_2 - \\sqrt{r_{a2}^2 - r_{b2}^2}`."""
        return self.line_of_action - math.sqrt(self.tip_radius(2) ** 2 - self.base_radius(2) ** 2)

    @property
    def path_end(self):
        """End of contact E (pinion tip): :math:`\\sqrt{r_{a1}^2 - r_{b1}^2}`."""
        return math.sqrt(self.tip_radius(1) ** 2 - self.base_radius(1) ** 2)

    @property
    def contact_ratio(self):
        """Transverse contact ratio :math:`\\varepsilon_\\alpha`."""
        return (self.path_end - self.path_start) / self.base_pitch

    @property
    def overlap_ratio(self):
        """Overlap ratio :math:`\\varepsilon_\\beta = b\\sin|\\beta|/(\\pi m_n)`."""
        return self.face_width * math.sin(abs(self.beta)) / (math.pi * self.module)

    @property
    def total_contact_ratio(self):
        """Total contact ratio :math:`\\varepsilon_\\gamma = \\varepsilon_\\alpha + \\varepsilon_\\beta`
        (ISO 6336-1:2019): a tooth pair is in contact somewhere on the face for
        :math:`\\varepsilon_\\gamma` mesh periods, so :math:`\\lfloor\\varepsilon_\\gamma\\rfloor`
        or :math:`\\lceil\\varepsilon_\\gamma\\rceil` pairs carry the load."""
        return self.contact_ratio + self.overlap_ratio

    @property
    def gear_ratio(self):
        return self.z2 / self.z1

    def mesh_frequency(self, speed: float, unit: str = "rpm", teeth: float | None = None) -> float:
        """Mesh frequency :math:`\\omega_m = z_1\\omega_1` at pinion speed ``speed``.

        Parameters
        ----------
        speed : float
            Pinion speed, in ``unit``.
        unit : {"rpm", "rad/s", "Hz"}
            The unit of ``speed``.
        teeth : float, optional
            Replaces :math:`z_1` (the real teeth of a bevel pinion, not the virtual ones).

        Returns
        -------
        float
            :math:`\\omega_m`, rad/s.
        """
        if unit not in SPEED_UNITS:
            raise InputError(f"unit: expected one of {', '.join(SPEED_UNITS)}, got {unit!r}")
        return (teeth or self.z1) * _number("speed", speed, 0) * SPEED_UNITS[unit]

    def mesh_period(self, speed: float, unit: str = "rpm", teeth: float | None = None) -> float:
        """Mesh period :math:`T_m = 2\\pi/\\omega_m`.

        Parameters
        ----------
        speed : float
            Pinion speed, in ``unit``.
        unit : {"rpm", "rad/s", "Hz"}
            The unit of ``speed``.
        teeth : float, optional
            Replaces :math:`z_1` (see :meth:`mesh_frequency`).

        Returns
        -------
        float
            :math:`T_m`, s.
        """
        return 2 * math.pi / self.mesh_frequency(speed, unit, teeth)

    def extra_dict(self) -> dict[str, Any]:
        """The derived quantities written besides the inputs (mm, degrees).

        Returns
        -------
        dict
            Contact and overlap ratios, working pressure angle, centre distance, base pitch
            and the radii of both gears.
        """
        return dict(
            contact_ratio=self.contact_ratio,
            overlap_ratio=self.overlap_ratio,
            total_contact_ratio=self.total_contact_ratio,
            working_pressure_angle=math.degrees(self.working_pressure_angle),
            centre_distance=self.centre_distance,
            base_pitch=self.base_pitch,
            pitch_radius=[self.pitch_radius(1), self.pitch_radius(2)],
            base_radius=[self.base_radius(1), self.base_radius(2)],
            tip_radius=[self.tip_radius(1), self.tip_radius(2)],
            root_radius=[self.root_radius(1), self.root_radius(2)],
        )


@dataclass(frozen=True)
class BevelPair(Result):
    """A bevel pair and its equivalent (Tredgold) cylindrical pair.

    Tredgold's approximation replaces the bevel pair by the cylindrical pair of its back cones at the
    mean cone distance :math:`R_m = R_e - b/2` (:math:`R_e = r_{e1}/\\sin\\delta_1`): virtual teeth
    :math:`z_{vi} = z_i/\\cos\\delta_i`, mean transverse module :math:`m_m = m_e R_m/R_e`, and the mean
    spiral angle :math:`\\beta_m` taken as the helix angle (normal module :math:`m_m\\cos\\beta_m`).
    It is an approximation: it ignores the varying module along the face, the tooth's taper and the
    localised (crowned) contact of real spiral bevel teeth. The mesh frequency uses the real teeth.

    Parameters
    ----------
    z1, z2 : int
    module : float
        Outer transverse module :math:`m_e`, mm.
    face_width : float
        Face width along the cone, mm.
    pressure_angle, spiral_angle : float
        Normal pressure angle and mean spiral angle, degrees.
    pitch_angle1, pitch_angle2 : float, optional
        Pitch cone angles, degrees; default from a 90 degree shaft angle, :math:`\\tan\\delta_1 = z_1/z_2`.
    """

    z1: int
    z2: int
    module: float
    face_width: float
    pressure_angle: float = 20.0
    spiral_angle: float = 0.0
    pitch_angle1: float = None
    pitch_angle2: float = None
    x1: float = 0.0
    x2: float = 0.0

    def __post_init__(self):
        d1 = self.pitch_angle1
        d1 = (
            math.degrees(math.atan2(self.z1, self.z2))
            if d1 is None
            else _number("pitch_angle1", d1, 0, 90)
        )
        d2 = self.pitch_angle2
        d2 = 90.0 - d1 if d2 is None else _number("pitch_angle2", d2, 0, 90)
        object.__setattr__(self, "pitch_angle1", d1)
        object.__setattr__(self, "pitch_angle2", d2)
        if self.face_width >= self.outer_cone_distance:
            raise InputError("face_width: must be shorter than the outer cone distance")
        _ = self.equivalent  # validate the equivalent pair now

    @property
    def outer_cone_distance(self):
        return (
            _number("module", self.module, 0)
            * self.z1
            / (2 * math.sin(math.radians(self.pitch_angle1)))
        )

    @property
    def mean_module(self):
        Re = self.outer_cone_distance
        return self.module * (Re - self.face_width / 2) / Re

    @property
    def equivalent(self):
        """The equivalent :class:`GearPair` (virtual teeth, mean normal module, spiral angle as helix angle)."""
        b = math.radians(self.spiral_angle)
        return GearPair(
            z1=self.z1 / math.cos(math.radians(self.pitch_angle1)),
            z2=self.z2 / math.cos(math.radians(self.pitch_angle2)),
            module=self.mean_module * math.cos(b),
            face_width=self.face_width,
            pressure_angle=self.pressure_angle,
            helix_angle=self.spiral_angle,
            x1=self.x1,
            x2=self.x2,
        )

    def mean_base_radius(self, i: int) -> float:
        """Base radius of the real gear's mean transverse section, :math:`z_i m_m\\cos\\alpha_t/2` (mm).

        Parameters
        ----------
        i : {1, 2}
            Pinion (1) or gear (2).

        Returns
        -------
        float
            The radius, mm.
        """
        z = self.z1 if i == 1 else self.z2
        return z * self.mean_module * math.cos(self.equivalent.alpha_t) / 2

    def extra_dict(self) -> dict[str, Any]:
        """The derived quantities written besides the inputs (mm, degrees).

        Returns
        -------
        dict
            The outer cone distance, the mean module and the equivalent pair.
        """
        return dict(
            outer_cone_distance=self.outer_cone_distance,
            mean_module=self.mean_module,
            equivalent=self.equivalent.to_dict(),
        )
