"""The plant's inputs in the form its compiled kernels take them: the state layout, the wind
and density tables against altitude, and the parafoil's parameters packed into one vector.

:mod:`dropsim.truth.dynamics` flies them (and exports every public name here too).

References
----------
docs/model/plant.md (the state and the equations of motion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dropsim import _fixed_order
from dropsim.errors import ParameterError
from dropsim.truth.parafoil import ParafoilParams

FloatArray = NDArray[np.float64]

__all__ = [
    "IX_D", "IX_E", "IX_N", "IX_P", "IX_PHI", "IX_PSI", "IX_Q", "IX_R", "IX_THETA", "IX_U",
    "IX_V", "IX_W", "MIN_AIRSPEED_MPS", "N_STATES", "DensityTable", "WindTable", "pack_params",
]  # fmt: skip

N_STATES = 12
#: Indices into the state vector.
IX_N, IX_E, IX_D, IX_PHI, IX_THETA, IX_PSI, IX_U, IX_V, IX_W, IX_P, IX_Q, IX_R = range(12)
#: Smallest airspeed used in the rate-damping scalings b/(2 Va), c/(2 Va) [m/s].
MIN_AIRSPEED_MPS = 0.5

#: Layout of the packed parameter vector given to the compiled kernels (:func:`pack_params`).
P_SCALARS = 22  # m S b c rho g CD0 CDa2 CYb CL0 CLa Cm0 Cma Cmq Clb Clp Clr Clda Cnb Cnp Cnr Cnda
P_RBM = P_SCALARS
P_IAM = P_RBM + 3
P_IROT = P_IAM + 9
P_MINV = P_IROT + 9
P_EXACT = P_MINV + 36
# The optional model terms (ParafoilParams): flags and values, zero when off.
P_X = P_EXACT + 1
X_AERO, X_AX, X_AZ = 0, 1, 2  # aerodynamic reference point on, its x and z [m]
X_CANOPY, X_CG, X_SG = 3, 4, 5  # canopy-axis aerodynamics on, cos and sin of incidence
X_PAY, X_PS, X_PCD0, X_PCDA2, X_PX, X_PZ = 6, 7, 8, 9, 10, 11  # payload drag
X_MUNK, X_CLPHI, X_CLDS, X_CDDS, X_CMDS = 12, 13, 14, 15, 16
P_SIZE = P_X + 17


@dataclass(frozen=True)
class WindTable:
    """Piecewise-linear horizontal wind against altitude (held constant outside the table).

    Parameters
    ----------
    altitude_m : ndarray, shape (n,)
        Strictly increasing altitudes above the ground [m].
    north_mps, east_mps : ndarray, shape (n,)
        Air velocity components, NED, the direction the air moves towards [m/s].
    """

    altitude_m: FloatArray
    north_mps: FloatArray
    east_mps: FloatArray

    def __post_init__(self) -> None:
        for name in ("altitude_m", "north_mps", "east_mps"):
            arr = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            if arr.ndim != 1 or arr.size == 0:
                raise ParameterError(name, "expected a non-empty 1-D array")
            if not np.all(np.isfinite(arr)):
                raise ParameterError(name, "expected finite values")
            object.__setattr__(self, name, arr)
        if not (self.altitude_m.size == self.north_mps.size == self.east_mps.size):
            raise ValueError("altitude_m, north_mps, east_mps: expected arrays of equal length")
        if np.any(np.diff(self.altitude_m) <= 0.0):
            raise ParameterError("altitude_m", "expected strictly increasing altitudes")

    @classmethod
    def uniform(cls, north_mps: float, east_mps: float) -> WindTable:
        """A wind that is the same at every altitude [m/s]."""
        return cls(np.array([0.0]), np.array([north_mps]), np.array([east_mps]))

    def at(self, altitude_m: float) -> tuple[float, float]:
        """Wind (north, east) at an altitude [m/s]."""
        return (
            float(np.interp(altitude_m, self.altitude_m, self.north_mps)),
            float(np.interp(altitude_m, self.altitude_m, self.east_mps)),
        )


@dataclass(frozen=True)
class DensityTable:
    """Piecewise-linear air density against altitude above the ground (held constant outside
    the table), the plant's per-step density input.

    Parameters
    ----------
    altitude_m : ndarray, shape (n,)
        Strictly increasing altitudes above the ground [m].
    density_kgpm3 : ndarray, shape (n,)
        Air density [kg/m^3] (> 0).
    """

    altitude_m: FloatArray
    density_kgpm3: FloatArray

    def __post_init__(self) -> None:
        for name in ("altitude_m", "density_kgpm3"):
            arr = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
                raise ParameterError(name, "expected a non-empty 1-D array of finite values")
            object.__setattr__(self, name, arr)
        if self.altitude_m.size != self.density_kgpm3.size:
            raise ValueError("altitude_m, density_kgpm3: expected arrays of equal length")
        if np.any(np.diff(self.altitude_m) <= 0.0):
            raise ParameterError("altitude_m", "expected strictly increasing altitudes")
        if np.any(self.density_kgpm3 <= 0.0):
            raise ParameterError("density_kgpm3", "expected > 0 kg/m^3")

    @classmethod
    def constant(cls, density_kgpm3: float) -> DensityTable:
        """The same density at every altitude [kg/m^3] (the paper's 1.225)."""
        return cls(np.array([0.0]), np.array([float(density_kgpm3)]))

    def at(self, altitude_m: float) -> float:
        """Density at an altitude above the ground [kg/m^3]."""
        return float(np.interp(altitude_m, self.altitude_m, self.density_kgpm3))


def pack_params(params: ParafoilParams) -> FloatArray:
    """Flatten the parameters and the inverted mass matrix for the compiled kernels."""
    p = params
    out = np.empty(P_SIZE)
    clda, cnda, clds, cdds, cmds = p.brake_derivatives()
    out[:P_SCALARS] = [
        p.mass_kg, p.canopy_area_m2, p.span_m, p.chord_m, p.air_density_kgpm3, p.gravity_mps2,
        p.CD0, p.CDa2, p.CYb, p.CL0, p.CLa, p.Cm0, p.Cma, p.Cmq,
        p.Clb, p.Clp, p.Clr, clda, p.Cnb, p.Cnp, p.Cnr, cnda,
    ]  # fmt: skip
    out[P_RBM:P_IAM] = p.r_bm_m()
    out[P_IAM:P_IROT] = p.apparent_mass_kg().ravel()
    out[P_IROT:P_MINV] = (p.inertia_kgm2() + p.apparent_inertia_kgm2()).ravel()
    out[P_MINV:P_EXACT] = _fixed_order.inv(p.mass_matrix()).ravel()
    out[P_EXACT] = 1.0 if p.exact_wind_apparent_mass else 0.0
    x = out[P_X:]
    x[X_AERO] = 1.0 if (p.aero_x_m != 0.0 or p.aero_z_m != 0.0) else 0.0
    x[X_AX], x[X_AZ] = p.aero_x_m, p.aero_z_m
    x[X_CANOPY] = 1.0 if p.aero_axes == "canopy" else 0.0
    x[X_CG], x[X_SG] = math.cos(p.incidence_rad), math.sin(p.incidence_rad)
    x[X_PAY] = 1.0 if p.payload_drag_area_m2 > 0.0 else 0.0
    x[X_PS], x[X_PCD0], x[X_PCDA2] = p.payload_drag_area_m2, p.payload_CD0, p.payload_CDa2
    x[X_PX], x[X_PZ] = p.payload_x_m, p.payload_z_m
    x[X_MUNK] = 1.0 if p.munk_moment else 0.0
    x[X_CLPHI], x[X_CLDS], x[X_CDDS], x[X_CMDS] = p.Clphi, clds, cdds, cmds
    return out
