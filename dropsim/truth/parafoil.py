"""Parafoil-and-payload parameters: Appendix 2 of Slegers & Yakimenko (2011).

The readings adopted where the paper is silent (CY0, Cl0 and Cn0 as sideslip derivatives,
+Ixz, Gamma = -12 deg, zBM = -1.1 m, brake normalised by d) are those of
``docs/model/readings.md#the-plant``, each pinned by the paper's eq. (35).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np
from numpy.typing import NDArray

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
    incidence_rad : canopy incidence Gamma [rad]; orients the apparent-mass tensors only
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

    def __post_init__(self) -> None:
        if not isinstance(self.exact_wind_apparent_mass, bool):
            raise ValueError(
                "exact_wind_apparent_mass: expected true or false, "
                f"got {self.exact_wind_apparent_mass!r}"
            )
        for f in fields(self):
            if f.name == "exact_wind_apparent_mass":
                continue
            value = getattr(self, f.name)
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise ValueError(f"{f.name}: expected a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"{f.name}: expected a finite number, got {value!r}")
        positive = (
            "mass_kg",
            "canopy_area_m2",
            "span_m",
            "chord_m",
            "Ixx_kgm2",
            "Iyy_kgm2",
            "Izz_kgm2",
            "brake_max_m",
            "air_density_kgpm3",
            "gravity_mps2",
        )
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name}: expected > 0, got {getattr(self, name)!r}")
        for name in ("am_A_kg", "am_B_kg", "am_C_kg", "ai_P_kgm2", "ai_Q_kgm2", "ai_R_kgm2"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name}: expected >= 0, got {getattr(self, name)!r}")
        if abs(self.incidence_rad) >= math.pi / 2:
            raise ValueError(
                f"incidence_rad: expected |Gamma| < pi/2 rad, got {self.incidence_rad!r}"
            )
        if np.min(np.linalg.eigvalsh(self.inertia_kgm2())) <= 0.0:
            raise ValueError(
                "Ixz_kgm2: inertia tensor [[Ixx,0,Ixz],[0,Iyy,0],[Ixz,0,Izz]] must be positive "
                f"definite (Ixz^2 < Ixx Izz), got Ixz = {self.Ixz_kgm2!r} kg m^2"
            )
        if self.CLa <= 0.0:
            raise ValueError(f"CLa: expected a positive lift slope, got {self.CLa!r}")
        if self.Cma >= 0.0:
            raise ValueError(
                "Cma: expected < 0 for a statically stable trim (alpha = -Cm0/Cma), "
                f"got {self.Cma!r}"
            )

    # -- derived matrices -------------------------------------------------------------------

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
        return t_cb.T @ np.diag(diag) @ t_cb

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
        m6[:3, 3:] = -i_am @ s_r
        m6[3:, :3] = s_r @ i_am
        m6[3:, 3:] = self.inertia_kgm2() + self.apparent_inertia_kgm2() - s_r @ i_am @ s_r
        return m6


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
