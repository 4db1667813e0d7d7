"""A position in the formats crews read: decimal degrees, degrees-minutes-seconds and MGRS.

MGRS (the Military Grid Reference System, on WGS84) comes from the ``mgrs`` package, which
wraps NGA's GEOTRANS; degrees-minutes-seconds are formatted here, rounded once, on the whole
number of hundredths of a second (so that ``59.999`` never shows as ``60.00``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Digits of an MGRS easting and northing: 5 is a 1 m grid square.
MGRS_PRECISION = 5
#: Decimal places of the seconds of a degrees-minutes-seconds position (0.01" is ~0.3 m).
DMS_DECIMALS = 2
#: Decimal places of decimal degrees (1e-6 deg is ~0.1 m).
DD_DECIMALS = 6


class GridRefError(ValueError):
    """A position that has no grid reference (outside the latitudes MGRS covers, not finite);
    the message is one line."""


@dataclass(frozen=True, kw_only=True)
class GridRef:
    """One position in every format.

    Attributes
    ----------
    latitude_deg, longitude_deg : float
        WGS84 [deg].
    decimal : str
        ``"47.010793 N, 7.996055 E"``.
    dms : str
        ``"47°00'38.86\\"N 7°59'45.80\\"E"``.
    mgrs : str
        ``"32T MT 12345 67890"`` (grid zone, 100 km square, easting, northing; 1 m).
    """

    latitude_deg: float
    longitude_deg: float
    decimal: str
    dms: str
    mgrs: str


def dms_parts(value_deg: float, decimals: int = DMS_DECIMALS) -> tuple[int, int, float]:
    """The whole degrees, whole minutes and seconds of ``|value_deg|``, the seconds rounded to
    ``decimals`` places before they are split (``0.9999999 deg`` is ``1 0 0``)."""
    scale = 10**decimals
    units = round(abs(value_deg) * 3600.0 * scale)
    degrees, rest = divmod(units, 3600 * scale)
    minutes, seconds = divmod(rest, 60 * scale)
    return int(degrees), int(minutes), seconds / scale


def dms_text(value_deg: float, positive: str, negative: str, decimals: int = DMS_DECIMALS) -> str:
    """``value_deg`` as ``D°MM'SS.ss"H`` with the hemisphere letter (``positive``: N or E)."""
    d, m, s = dms_parts(value_deg, decimals)
    width = 3 + decimals if decimals else 2
    return f"{d}°{m:02d}'{s:0{width}.{decimals}f}\"{negative if value_deg < 0 else positive}"


def mgrs_text(latitude_deg: float, longitude_deg: float, precision: int = MGRS_PRECISION) -> str:
    """The MGRS reference of a WGS84 position, spaced as it is read aloud
    (``"32T MT 12345 67890"``).

    Raises
    ------
    GridRefError
        A latitude outside -80..84 deg (MGRS uses UPS there; this card does not), or not finite.
    """
    import mgrs

    if not (math.isfinite(latitude_deg) and math.isfinite(longitude_deg)):
        raise GridRefError(f"latitude_deg: expected a finite position, got {latitude_deg!r}")
    if not -80.0 <= latitude_deg <= 84.0:
        raise GridRefError(
            f"latitude_deg: MGRS grid references here are for -80 to 84 deg, got {latitude_deg:g}"
        )
    try:
        raw = str(mgrs.MGRS().toMGRS(latitude_deg, longitude_deg, MGRSPrecision=precision))
    except Exception as exc:  # the extension raises its own error types
        raise GridRefError(f"latitude_deg: no MGRS reference ({exc})") from None
    digits = 2 * precision
    head, east, north = raw[:-digits], raw[-digits:-precision], raw[-precision:]
    return f"{head[:-2]} {head[-2:]} {east} {north}"


def grid_ref(latitude_deg: float, longitude_deg: float) -> GridRef:
    """A WGS84 position in every format (:class:`GridRef`)."""
    lat, lon = latitude_deg, longitude_deg
    lon = (lon + 180.0) % 360.0 - 180.0
    return GridRef(
        latitude_deg=lat,
        longitude_deg=lon,
        decimal=(
            f"{abs(lat):.{DD_DECIMALS}f} {'S' if lat < 0 else 'N'}, "
            f"{abs(lon):.{DD_DECIMALS}f} {'W' if lon < 0 else 'E'}"
        ),
        dms=f"{dms_text(lat, 'N', 'S')} {dms_text(lon, 'E', 'W')}",
        mgrs=mgrs_text(lat, lon),
    )
