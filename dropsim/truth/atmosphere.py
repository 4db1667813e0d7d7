"""Air density truth: a constant density (the paper's), the 1976 standard atmosphere, or a
measured profile (a sounding's temperature and pressure, or its density).

The plant reads the density at every RK4 stage from a piecewise-linear table against
altitude above the ground (``dynamics.DensityTable``), built here for one drop by
:meth:`Atmosphere.table` from the ground's elevation above mean sea level. The ISA is
evaluated at the geometric altitude above sea level, ``elevation + altitude above ground``,
through the geopotential altitude ``H = r0 z / (r0 + z)``, ``r0 = 6 356 766 m``.

See ``docs/model/atmosphere-and-site.md#standard-atmosphere``.

References
----------
U.S. Standard Atmosphere, 1976 (NOAA/NASA/USAF): sea-level values, the gas constant, the
effective Earth radius and the lapse rates of the two lowest layers (to 20 km geopotential).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from dropsim import _fixed_order
from dropsim.errors import ParameterError

FloatArray = NDArray[np.float64]

#: Sea-level temperature [K], pressure [Pa] of the 1976 standard atmosphere.
ISA_T0_K = 288.15
ISA_P0_PA = 101_325.0
#: Specific gas constant of dry air, R* / M0 = 8.31432 / 0.0289644 [J/(kg K)].
ISA_R_JPKGK = 8.31432 / 0.0289644
#: Standard gravity [m/s^2] and the effective Earth radius of the geopotential [m].
ISA_G0_MPS2 = 9.80665
ISA_R0_M = 6_356_766.0
#: Lapse rate of the troposphere [K/m] and the geopotential tropopause and top [m].
ISA_LAPSE_KPM = -0.0065
ISA_TROPOPAUSE_M = 11_000.0
ISA_TOP_M = 20_000.0
#: Spacing of the per-drop density table [m]: linear interpolation of the ISA between nodes
#: 10 m apart is off by dz^2 rho'' / 8, about 1e-7 relative (density scale height ~ 9 km).
TABLE_STEP_M = 10.0


def isa_density_kgpm3(
    altitude_msl_m: float | FloatArray, temperature_offset_K: float = 0.0
) -> float | FloatArray:
    """ISA 1976 density at a geometric altitude above mean sea level [kg/m^3].

    Parameters
    ----------
    altitude_msl_m : float or ndarray
        Geometric altitude above mean sea level [m], -5000 to 20 000 geopotential.
    temperature_offset_K : float
        ISA deviation: the temperature is the standard one plus this [K] and the pressure
        the standard one at the same altitude (the usual "ISA + dT" day), so the density
        is ``p_ISA / (R (T_ISA + dT))``.
    """
    z = np.asarray(altitude_msl_m, dtype=np.float64)
    h = ISA_R0_M * z / (ISA_R0_M + z)  # geopotential altitude
    if np.any(h > ISA_TOP_M) or np.any(h < -5000.0):
        raise ParameterError("altitude_msl_m", "the ISA is tabulated here from -5 km to 20 km")
    t11 = ISA_T0_K + ISA_LAPSE_KPM * ISA_TROPOPAUSE_M
    expo = -ISA_G0_MPS2 / (ISA_R_JPKGK * ISA_LAPSE_KPM)
    p11 = ISA_P0_PA * (t11 / ISA_T0_K) ** expo
    low = h <= ISA_TROPOPAUSE_M
    t = np.where(low, ISA_T0_K + ISA_LAPSE_KPM * h, t11)
    # the C library's pow and exp element by element (numpy's may dispatch to other code)
    p = np.where(
        low,
        ISA_P0_PA
        * _fixed_order.elementwise(lambda v: math.pow(v, expo), np.maximum(t, 1.0) / ISA_T0_K),
        p11
        * _fixed_order.elementwise(
            math.exp, -ISA_G0_MPS2 * (h - ISA_TROPOPAUSE_M) / (ISA_R_JPKGK * t11)
        ),
    )
    rho = p / (ISA_R_JPKGK * (t + temperature_offset_K))
    return float(rho) if rho.ndim == 0 else rho


#: Accepted density of a profile row [kg/m^3]: the ISA gives 1.35 at -1 km and 0.09 at 20 km.
PROFILE_DENSITY_RANGE_KGPM3 = (0.05, 1.6)


def density_from_temperature_pressure_kgpm3(
    temperature_K: float | FloatArray, pressure_Pa: float | FloatArray
) -> float | FloatArray:
    """Density of dry air from the ideal-gas law, ``rho = p / (R T)`` [kg/m^3].

    ``R`` is the 1976 standard's :data:`ISA_R_JPKGK` (287.05 J/(kg K)). Moisture is not
    modelled: humid air is lighter by about ``0.378 e / p`` (``e`` the vapour pressure), at
    most about 1 % in temperate air and 2 % in hot, saturated air near the ground.
    """
    t = np.asarray(temperature_K, dtype=np.float64)
    p = np.asarray(pressure_Pa, dtype=np.float64)
    rho = p / (ISA_R_JPKGK * t)
    return float(rho) if rho.ndim == 0 else rho


@dataclass(frozen=True, kw_only=True)
class Atmosphere:
    """The air density a drop flies in.

    Attributes
    ----------
    model : {"constant", "isa", "profile"}
        ``constant``: ``density_kgpm3`` at every altitude (the paper's 1.225 kg/m^3).
        ``isa``: the 1976 standard atmosphere at the geometric altitude above sea level.
        ``profile``: a measured density against altitude above the ground (a sounding),
        linear between rows, the top row's value above it.
    density_kgpm3 : float
        The constant density [kg/m^3] (``constant`` only).
    temperature_offset_K : float
        ISA deviation [K] (``isa`` only), -60 to 60.
    profile_altitude_m : tuple of float
        Altitudes above the ground of the profile's rows [m] (``profile`` only), strictly
        increasing, the first at the ground (0).
    profile_density_kgpm3 : tuple of float
        Density at those rows [kg/m^3] (``profile`` only), each in
        :data:`PROFILE_DENSITY_RANGE_KGPM3`.
    """

    model: Literal["constant", "isa", "profile"] = "constant"
    density_kgpm3: float = 1.225
    temperature_offset_K: float = 0.0
    profile_altitude_m: tuple[float, ...] = ()
    profile_density_kgpm3: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.model not in ("constant", "isa", "profile"):
            raise ParameterError(
                "model", f"expected one of: constant, isa, profile, got {self.model!r}"
            )
        self._check_profile()
        rho = self.density_kgpm3
        if not (math.isfinite(rho) and 0.01 <= rho <= 2.0):
            raise ParameterError("density_kgpm3", f"expected 0.01 to 2 kg/m^3, got {rho!r}")
        dt = self.temperature_offset_K
        if not (math.isfinite(dt) and -60.0 <= dt <= 60.0):
            raise ParameterError("temperature_offset_K", f"expected -60 to 60 K, got {dt!r}")

    def _check_profile(self) -> None:
        alt, rho = self.profile_altitude_m, self.profile_density_kgpm3
        if self.model != "profile":
            if alt or rho:
                raise ParameterError("profile_altitude_m", "only a profile atmosphere has rows")
            return
        if not alt or len(alt) != len(rho):
            raise ParameterError(
                "profile_altitude_m", "expected one or more rows, as many as profile_density_kgpm3"
            )
        if not all(math.isfinite(a) for a in alt) or alt[0] != 0.0:
            raise ParameterError(
                "profile_altitude_m",
                f"expected finite altitudes from the ground (0 m), got {alt[0]!r} first",
            )
        if any(not b > a for a, b in itertools.pairwise(alt)):
            raise ParameterError("profile_altitude_m", "expected strictly increasing altitudes")
        lo, hi = PROFILE_DENSITY_RANGE_KGPM3
        for a, r in zip(alt, rho, strict=True):
            if not (math.isfinite(r) and lo <= r <= hi):
                raise ParameterError(
                    "profile_density_kgpm3",
                    f"expected {lo:g} to {hi:g} kg/m^3, got {r!r} at {a:g} m",
                )

    def density_at_kgpm3(self, altitude_msl_m: float, *, ground_elevation_m: float = 0.0) -> float:
        """Density at a geometric altitude above mean sea level [kg/m^3] (a profile is
        read at ``altitude_msl_m - ground_elevation_m`` above the ground)."""
        if self.model == "constant":
            return self.density_kgpm3
        if self.model == "profile":
            return float(
                np.interp(
                    altitude_msl_m - ground_elevation_m,
                    self.profile_altitude_m,
                    self.profile_density_kgpm3,
                )
            )
        return float(isa_density_kgpm3(altitude_msl_m, self.temperature_offset_K))

    def table(
        self, *, ground_elevation_m: float, top_altitude_m: float
    ) -> tuple[FloatArray, FloatArray]:
        """The density against altitude above the ground, for the plant.

        Parameters
        ----------
        ground_elevation_m : float
            Elevation of the ground above mean sea level [m].
        top_altitude_m : float
            Highest altitude above the ground needed [m]; above it the top value holds.

        Returns
        -------
        (altitude_m, density_kgpm3) : tuple of ndarray
            One node for ``constant`` (exactly ``density_kgpm3``); nodes every
            :data:`TABLE_STEP_M` from 0 to at least ``top_altitude_m`` for ``isa``; the
            profile's own rows for ``profile`` (the plant holds the top row's value above it).
        """
        if self.model == "constant":
            return np.array([0.0]), np.array([self.density_kgpm3])
        if self.model == "profile":
            return (
                np.array(self.profile_altitude_m, dtype=np.float64),
                np.array(self.profile_density_kgpm3, dtype=np.float64),
            )
        n = max(1, math.ceil(max(top_altitude_m, 0.0) / TABLE_STEP_M)) + 1
        alt = np.arange(n, dtype=np.float64) * TABLE_STEP_M
        rho = np.asarray(isa_density_kgpm3(alt + ground_elevation_m, self.temperature_offset_K))
        return alt, rho
