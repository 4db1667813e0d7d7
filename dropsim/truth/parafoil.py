"""Parafoil-and-payload parameters: Appendix 2 of Slegers & Yakimenko (2011).

The readings adopted where the paper is silent (CY0, Cl0 and Cn0 as sideslip derivatives,
+Ixz, Gamma = -12 deg, zBM = -1.1 m, brake normalised by d) are those of
``docs/model/readings.md#the-plant``, each pinned by the paper's eq. (35).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from dropsim import _fixed_order
from dropsim.errors import ParameterError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class ParafoilParams:
    """Physical and aerodynamic parameters of a parafoil-and-payload system.

    Defaults are the 2.3 kg system of the paper's Appendix 2. All values SI; angles in rad.
    Aerodynamic coefficients are system coefficients about the mass centre (payload drag
    folded in); rate derivatives use the b/(2 Va) and c/(2 Va) scalings.

    Attributes
    ----------
    mass_kg : system mass m [kg]
    canopy_area_m2, span_m, chord_m : S_p, b, c [m^2, m, m]
    incidence_rad : canopy incidence (rigging) Gamma [rad], positive nose up; orients the
        apparent-mass tensors, and the aerodynamic coefficients with ``aero_axes = "canopy"``
    Ixx_kgm2, Iyy_kgm2, Izz_kgm2, Ixz_kgm2 : inertia about the mass centre, body axes
        [kg m^2]; ``Ixz_kgm2`` is the (1, 3) entry of the tensor as written
        (docs/model/readings.md#the-plant)
    am_A_kg, am_B_kg, am_C_kg : apparent mass, canopy axes [kg]
    ai_P_kgm2, ai_Q_kgm2, ai_R_kgm2 : apparent inertia, canopy axes [kg m^2]
    xBM_m, zBM_m : mass centre to apparent-mass centre, body axes [m]
    brake_max_m : maximum brake deflection d [m]; the model's input is delta_a / d
    CD0 ... Cnda : aerodynamic coefficients [-] (per rad for derivatives)
    air_density_kgpm3 : rho [kg/m^3] (docs/model/readings.md#the-plant: 1.225)
    gravity_mps2 : g [m/s^2]
    exact_wind_apparent_mass : bool
        Include the rotation of the wind seen in body axes in the apparent-mass acceleration,
        the force -I_AM (omega x T_IB W) and its moment
        (docs/model/plant.md#exact-wind-apparent-mass). Off by default, as in
        Slegers-type models; with it the model is exactly Galilean-invariant in a uniform wind.

    The optional model terms below are off by default (the plant is then the paper's, bit for
    bit); ``docs/reference/vehicle.md`` states each one's convention.

    aero_x_m, aero_z_m : aerodynamic reference point (canopy aerodynamic centre) relative to
        the mass centre, body axes [m]. The canopy's air velocity is taken there (v_a + omega
        x r) and the aerodynamic force's moment r x F is added about the mass centre.
    aero_axes : {"body", "canopy"}
        Axes of the aerodynamic coefficients. ``"canopy"``: alpha, beta, the rates and the
        coefficients are in the canopy axes, the body axes rotated about y by
        ``incidence_rad`` (the rigging angle, positive nose up), as the apparent mass is.
    payload_drag_area_m2, payload_CD0, payload_CDa2, payload_x_m, payload_z_m : payload drag
        D = 1/2 rho S_p (CD0 + CDa2 alpha_p^2) |v_p| v_p against the payload's own air
        velocity v_p = v_a + omega x r_p at (x, 0, z) from the mass centre [m^2, -, -, m, m].
    munk_moment : bool
        Add the Munk moment of the apparent mass, -v_M x (I_AM v_M), v_M the air velocity of
        the apparent-mass centre.
    Clphi : roll moment per radian of bank angle [-] (a pendulum-type roll stiffness).
    CLds, CDds, Cmds : lift, drag and pitch moment per unit of symmetric brake [-].
    brake_unit : {"fraction", "m", "rad"}
        Unit the brake derivatives (Clda, Cnda, CLds, CDds, Cmds) are given per. The plant's
        inputs are always fractions of full deflection (delta_a / d in [-1, 1], delta_s / d
        in [0, 1]); a derivative per metre is multiplied by ``brake_max_m``, one per radian
        by ``brake_max_rad``.
    brake_max_rad : full trailing-edge deflection angle [rad] (``brake_unit = "rad"`` only).
    brake_sign : {"right_minus_left", "left_minus_right"}
        Definition of the asymmetric brake the Clda and Cnda are given for; the plant's input
        is always right minus left (positive turns right for Cnda > 0).

    References
    ----------
    Slegers & Yakimenko (2011), Appendix 2; docs/model/plant.md#parameters,
    docs/model/readings.md#the-plant.
    """

    mass_kg: float = 2.3
    canopy_area_m2: float = 1.1
    span_m: float = 1.35
    chord_m: float = 0.75
    incidence_rad: float = math.radians(-12.0)
    Ixx_kgm2: float = 0.423
    Iyy_kgm2: float = 0.401
    Izz_kgm2: float = 0.052
    Ixz_kgm2: float = 0.027
    am_A_kg: float = 0.012
    am_B_kg: float = 0.032
    am_C_kg: float = 0.423
    ai_P_kgm2: float = 0.054
    ai_Q_kgm2: float = 0.13
    ai_R_kgm2: float = 0.0024
    xBM_m: float = 0.05
    zBM_m: float = -1.1
    brake_max_m: float = 0.13
    CD0: float = 0.25
    CDa2: float = 0.12
    CYb: float = 0.23
    CL0: float = 0.091
    CLa: float = 0.90
    Cm0: float = 0.35
    Cma: float = -0.72
    Cmq: float = -1.49
    Clb: float = -0.036
    Clp: float = -0.84
    Clr: float = -0.082
    Clda: float = -0.0035
    Cnb: float = -0.0015
    Cnp: float = -0.082
    Cnr: float = -0.27
    Cnda: float = 0.0115
    air_density_kgpm3: float = 1.225
    gravity_mps2: float = 9.81
    exact_wind_apparent_mass: bool = False
    aero_x_m: float = 0.0
    aero_z_m: float = 0.0
    aero_axes: Literal["body", "canopy"] = "body"
    payload_drag_area_m2: float = 0.0
    payload_CD0: float = 0.0
    payload_CDa2: float = 0.0
    payload_x_m: float = 0.0
    payload_z_m: float = 0.0
    munk_moment: bool = False
    Clphi: float = 0.0
    CLds: float = 0.0
    CDds: float = 0.0
    Cmds: float = 0.0
    brake_unit: Literal["fraction", "m", "rad"] = "fraction"
    brake_max_rad: float | None = None
    brake_sign: Literal["right_minus_left", "left_minus_right"] = "right_minus_left"

    def __post_init__(self) -> None:
        self._check_types()
        self._check_signs()
        self._check_inertia()
        self._check_aerodynamics()

    def _check_types(self) -> None:
        """Flags are booleans, choices among their options, every other field a finite
        number (``brake_max_rad`` may be ``None``)."""
        for name in _FLAGS:
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(name, f"expected true or false, got {getattr(self, name)!r}")
        for name, options in _CHOICES.items():
            if getattr(self, name) not in options:
                raise ParameterError(
                    name, f"expected one of {', '.join(options)}, got {getattr(self, name)!r}"
                )
        for f in fields(self):
            if f.name in _FLAGS or f.name in _CHOICES:
                continue
            if f.name == "brake_max_rad" and self.brake_max_rad is None:
                continue
            value = getattr(self, f.name)
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise ParameterError(f.name, f"expected a number, got {value!r}")
            if not math.isfinite(value):
                raise ParameterError(f.name, f"expected a finite number, got {value!r}")

    def _check_signs(self) -> None:
        """Sizes, masses, inertias and the air are positive; apparent masses and the
        payload's drag are not negative."""
        for name in _POSITIVE:
            if getattr(self, name) <= 0.0:
                raise ParameterError(name, f"expected > 0, got {getattr(self, name)!r}")
        for name in _NONNEGATIVE:
            if getattr(self, name) < 0.0:
                raise ParameterError(name, f"expected >= 0, got {getattr(self, name)!r}")

    def _check_inertia(self) -> None:
        """The rigging angle below a right angle and the inertia tensor positive definite."""
        if abs(self.incidence_rad) >= math.pi / 2:
            raise ParameterError(
                "incidence_rad", f"expected |Gamma| < pi/2 rad, got {self.incidence_rad!r}"
            )
        # Ixx, Iyy, Izz > 0: positive definite when the x-z minor is (Sylvester's criterion)
        if not self.Ixx_kgm2 * self.Izz_kgm2 - self.Ixz_kgm2 * self.Ixz_kgm2 > 0.0:
            raise ParameterError(
                "Ixz_kgm2",
                "inertia tensor [[Ixx,0,Ixz],[0,Iyy,0],[Ixz,0,Izz]] must be positive "
                f"definite (Ixz^2 < Ixx Izz), got Ixz = {self.Ixz_kgm2!r} kg m^2",
            )

    def _check_aerodynamics(self) -> None:
        """A drag, a lift slope and a stable trim; a full deflection for a brake in rad."""
        if self.CD0 < 0.0:
            raise ParameterError("CD0", f"expected >= 0 (a drag, not a thrust), got {self.CD0!r}")
        if self.CDa2 < 0.0:
            raise ParameterError(
                "CDa2", f"expected >= 0 (drag grows with alpha), got {self.CDa2!r}"
            )
        if self.brake_unit == "rad" and not (
            self.brake_max_rad is not None and self.brake_max_rad > 0.0
        ):
            raise ParameterError(
                "brake_max_rad",
                "expected > 0 rad (the full deflection) with brake_unit = rad, "
                f"got {self.brake_max_rad!r}",
            )
        if self.CLa <= 0.0:
            raise ParameterError("CLa", f"expected a positive lift slope, got {self.CLa!r}")
        if self.Cma >= 0.0:
            raise ParameterError(
                "Cma",
                f"expected < 0 for a statically stable trim (alpha = -Cm0/Cma), got {self.Cma!r}",
            )

    # -- derived matrices -------------------------------------------------------------------

    def brake_scale(self) -> float:
        """Full deflection in ``brake_unit``: the factor from a derivative per unit to one
        per fraction of full deflection."""
        if self.brake_unit == "m":
            return self.brake_max_m
        if self.brake_unit == "rad":
            assert self.brake_max_rad is not None  # checked in __post_init__
            return self.brake_max_rad
        return 1.0

    def brake_derivatives(self) -> tuple[float, float, float, float, float]:
        """Clda, Cnda, CLds, CDds, Cmds per fraction of full deflection, with the asymmetric
        pair for a right-minus-left input [-]."""
        k = self.brake_scale()
        sign = -1.0 if self.brake_sign == "left_minus_right" else 1.0
        return (
            self.Clda * k * sign,
            self.Cnda * k * sign,
            self.CLds * k,
            self.CDds * k,
            self.Cmds * k,
        )

    def canopy_to_body_dcm(self) -> FloatArray:
        """T_CB: body-axis vector to canopy axes (rotation about y by ``incidence_rad``)."""
        g = self.incidence_rad
        return np.array(
            [[math.cos(g), 0.0, -math.sin(g)], [0.0, 1.0, 0.0], [math.sin(g), 0.0, math.cos(g)]]
        )

    def r_aero_m(self) -> FloatArray:
        """Mass centre to aerodynamic reference point, body axes [m], (3,)."""
        return np.array([self.aero_x_m, 0.0, self.aero_z_m])

    def r_payload_m(self) -> FloatArray:
        """Mass centre to payload drag point, body axes [m], (3,)."""
        return np.array([self.payload_x_m, 0.0, self.payload_z_m])

    def inertia_kgm2(self) -> FloatArray:
        """Inertia tensor I_T about the mass centre, body axes [kg m^2], (3, 3)."""
        return np.array(
            [
                [self.Ixx_kgm2, 0.0, self.Ixz_kgm2],
                [0.0, self.Iyy_kgm2, 0.0],
                [self.Ixz_kgm2, 0.0, self.Izz_kgm2],
            ]
        )

    def _canopy_to_body(self, diag: tuple[float, float, float]) -> FloatArray:
        g = self.incidence_rad
        t_cb = np.array(
            [[math.cos(g), 0.0, -math.sin(g)], [0.0, 1.0, 0.0], [math.sin(g), 0.0, math.cos(g)]]
        )
        return _fixed_order.matmul(_fixed_order.matmul(t_cb.T, np.diag(diag)), t_cb)

    def apparent_mass_kg(self) -> FloatArray:
        """Apparent-mass tensor I_AM in body axes [kg], (3, 3)
        (docs/model/plant.md#apparent-mass)."""
        return self._canopy_to_body((self.am_A_kg, self.am_B_kg, self.am_C_kg))

    def apparent_inertia_kgm2(self) -> FloatArray:
        """Apparent-inertia tensor I_AI in body axes [kg m^2], (3, 3)
        (docs/model/plant.md#apparent-mass)."""
        return self._canopy_to_body((self.ai_P_kgm2, self.ai_Q_kgm2, self.ai_R_kgm2))

    def r_bm_m(self) -> FloatArray:
        """Mass centre to apparent-mass centre, body axes [m], (3,)."""
        return np.array([self.xBM_m, 0.0, self.zBM_m])

    def mass_matrix(self) -> FloatArray:
        """Constant 6x6 generalised mass matrix M6 of docs/model/plant.md#mass-matrix (SI)."""
        i_am = self.apparent_mass_kg()
        s_r = skew(self.r_bm_m())
        m6 = np.zeros((6, 6))
        m6[:3, :3] = self.mass_kg * np.eye(3) + i_am
        matmul = _fixed_order.matmul
        m6[:3, 3:] = matmul(-i_am, s_r)
        m6[3:, :3] = matmul(s_r, i_am)
        m6[3:, 3:] = (
            self.inertia_kgm2() + self.apparent_inertia_kgm2() - matmul(matmul(s_r, i_am), s_r)
        )
        return m6


_FLAGS = ("exact_wind_apparent_mass", "munk_moment")
_CHOICES: dict[str, tuple[str, ...]] = {
    "aero_axes": ("body", "canopy"),
    "brake_unit": ("fraction", "m", "rad"),
    "brake_sign": ("right_minus_left", "left_minus_right"),
}
#: Fields that must be > 0: sizes, the mass, the principal inertias, the air and gravity.
_POSITIVE = (
    "mass_kg", "canopy_area_m2", "span_m", "chord_m", "Ixx_kgm2", "Iyy_kgm2", "Izz_kgm2",
    "brake_max_m", "air_density_kgpm3", "gravity_mps2",
)  # fmt: skip
#: Fields that must be >= 0: the apparent masses and inertias, the payload's drag.
_NONNEGATIVE = (
    "am_A_kg", "am_B_kg", "am_C_kg", "ai_P_kgm2", "ai_Q_kgm2", "ai_R_kgm2",
    "payload_drag_area_m2", "payload_CD0", "payload_CDa2",
)  # fmt: skip


def skew(a: FloatArray) -> FloatArray:
    """Skew-symmetric matrix S(a) with S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


#: Named parafoil variants. ``slegers2011`` is Appendix 2 as printed;
#: ``slegers2011_recalibrated`` is the minimal change of docs/model/plant.md#recalibrated-variant
#: (CD0 = 0.214,
#: Cm0 = 0.3654) that glides at the 6.82 / 3.05 m/s the paper quotes.
PARAFOIL_VARIANTS: dict[str, ParafoilParams] = {
    "slegers2011": ParafoilParams(),
    "slegers2011_recalibrated": replace(ParafoilParams(), CD0=0.214, Cm0=0.3654),
}


def parafoil_by_name(name: str) -> ParafoilParams:
    """Return a named parafoil variant; the error lists the valid names."""
    try:
        return PARAFOIL_VARIANTS[name]
    except KeyError:
        valid = ", ".join(sorted(PARAFOIL_VARIANTS))
        raise ValueError(f"unknown parafoil {name!r}: expected one of {valid}") from None


@dataclass(frozen=True, kw_only=True)
class MassPart:
    """One rigid part of the system (payload or canopy) for :func:`combine_parts`.

    Attributes
    ----------
    mass_kg : float
        Its mass [kg].
    x_m, z_m : float
        Its mass centre from the file's reference point, body axes (x forward, z down) [m].
    Ixx_kgm2, Iyy_kgm2, Izz_kgm2, Ixz_kgm2 : float
        Its own inertia about its own mass centre, body axes [kg m^2]; ``Ixz_kgm2`` is the
        tensor's (1, 3) entry as for :class:`ParafoilParams`. Zero: a point mass.
    """

    mass_kg: float
    x_m: float = 0.0
    z_m: float = 0.0
    Ixx_kgm2: float = 0.0
    Iyy_kgm2: float = 0.0
    Izz_kgm2: float = 0.0
    Ixz_kgm2: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise ParameterError(f.name, f"expected a number, got {value!r}")
            if not math.isfinite(value):
                raise ParameterError(f.name, f"expected a finite number, got {value!r}")
        if self.mass_kg <= 0.0:
            raise ParameterError("mass_kg", f"expected > 0 kg, got {self.mass_kg!r}")
        for name in ("Ixx_kgm2", "Iyy_kgm2", "Izz_kgm2"):
            if getattr(self, name) < 0.0:
                raise ParameterError(name, f"expected >= 0 kg m^2, got {getattr(self, name)!r}")

    @classmethod
    def box(cls, *, mass_kg: float, x_m: float, z_m: float, size_m: tuple[float, ...]) -> MassPart:
        """A solid cuboid of edges (x, y, z) [m]: I_xx = m (y^2 + z^2) / 12 and so on."""
        if len(size_m) != 3 or not all(math.isfinite(s) and s >= 0.0 for s in size_m):
            raise ParameterError("box_m", f"expected three edges >= 0 m (x, y, z), got {size_m!r}")
        lx, ly, lz = size_m
        k = mass_kg / 12.0
        return cls(
            mass_kg=mass_kg,
            x_m=x_m,
            z_m=z_m,
            Ixx_kgm2=k * (ly**2 + lz**2),
            Iyy_kgm2=k * (lx**2 + lz**2),
            Izz_kgm2=k * (lx**2 + ly**2),
        )


def combine_parts(parts: tuple[MassPart, ...]) -> tuple[float, float, float, FloatArray]:
    """Total mass, mass-centre position and inertia about it of rigid parts.

    Returns
    -------
    mass_kg : float
    x_cg_m, z_cg_m : float
        The mass centre from the parts' reference point, body axes [m].
    inertia_kgm2 : ndarray, shape (3, 3)
        The tensor about the mass centre: each part's own plus m (|d|^2 E - d d^T).
    """
    mass = sum(p.mass_kg for p in parts)
    x_cg = sum(p.mass_kg * p.x_m for p in parts) / mass
    z_cg = sum(p.mass_kg * p.z_m for p in parts) / mass
    inertia = np.zeros((3, 3))
    for p in parts:
        own = np.array(
            [[p.Ixx_kgm2, 0.0, p.Ixz_kgm2], [0.0, p.Iyy_kgm2, 0.0], [p.Ixz_kgm2, 0.0, p.Izz_kgm2]]
        )
        d = np.array([p.x_m - x_cg, 0.0, p.z_m - z_cg])
        d_sq = _fixed_order.dot(d.tolist(), d.tolist())
        inertia += own + p.mass_kg * (d_sq * np.eye(3) - np.outer(d, d))
    return mass, x_cg, z_cg, inertia


#: Fields a complete vehicle file must give (the optional model terms, the environment and
#: the brake's scale are not among them).
REQUIRED_FIELDS = (
    "mass_kg", "canopy_area_m2", "span_m", "chord_m", "incidence_rad",
    "Ixx_kgm2", "Iyy_kgm2", "Izz_kgm2", "Ixz_kgm2",
    "am_A_kg", "am_B_kg", "am_C_kg", "ai_P_kgm2", "ai_Q_kgm2", "ai_R_kgm2",
    "xBM_m", "zBM_m",
    "CD0", "CDa2", "CYb", "CL0", "CLa", "Cm0", "Cma", "Cmq",
    "Clb", "Clp", "Clr", "Clda", "Cnb", "Cnp", "Cnr", "Cnda",
)  # fmt: skip
#: Fields that are positions from the mass centre (from the reference point with parts).
POSITION_FIELDS = ("xBM_m", "zBM_m", "aero_x_m", "aero_z_m", "payload_x_m", "payload_z_m")


def with_mass(params: ParafoilParams, mass_kg: float) -> ParafoilParams:
    """The same vehicle at another mass, every part scaled alike: the inertia in proportion
    to the mass, the geometry, aerodynamics and apparent mass (air, not vehicle) unchanged."""
    k = mass_kg / params.mass_kg
    return replace(
        params,
        mass_kg=mass_kg,
        Ixx_kgm2=params.Ixx_kgm2 * k,
        Iyy_kgm2=params.Iyy_kgm2 * k,
        Izz_kgm2=params.Izz_kgm2 * k,
        Ixz_kgm2=params.Ixz_kgm2 * k,
    )
