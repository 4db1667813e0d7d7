"""The ``guidance`` section (the law and its parameters) and the ``prior`` section (what the
flight software is told of the wind and its own speeds)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

from dropsim.gnc.guidance import entry_point_laws, guidance_law
from dropsim.io.fields import (
    FieldReader,
    dataclass_section,
    direction_hint,
    direction_value,
    join_key,
    section_keys,
)


@dataclasses.dataclass(frozen=True)
class PriorSection:
    wind_ned_mps: tuple[float, float] | None = None
    wind_from_truth: bool = False
    wind_from_forecast: bool = True
    airspeed_h_mps: float | None = None
    sink_rate_mps: float | None = None


#: The spellings of ``prior.wind`` other than a mapping.
_PRIOR_WINDS = ("forecast", "calm", "true_wind")


def prior_section(r: FieldReader, node: Any, key: str) -> PriorSection:
    m = r.mapping(node, key, optional=True)
    r.check_keys(m, key, ("wind", "airspeed_h_mps", "sink_rate_mps"), ())
    speeds: dict[str, float | None] = {}
    for k in ("airspeed_h_mps", "sink_rate_mps"):
        v = m.get(k)
        if v is not None:
            v = r.number(v, join_key(key, k))
            if not v > 0.0:
                raise r.error(join_key(key, k), f"expected > 0 m/s or null, got {v!r}")
        speeds[k] = v
    wkey = join_key(key, "wind")
    wind = m.get("wind", "forecast")
    ned: tuple[float, float] | None = None
    from_truth = False
    forecast = False
    if isinstance(wind, str) or wind is None:
        choice = r.choice(wind, wkey, _PRIOR_WINDS)
        from_truth = choice == "true_wind"
        forecast = choice == "forecast"
    else:
        w = r.mapping(wind, wkey)
        if "heading_deg" in w:
            raise r.error(join_key(wkey, "heading_deg"), direction_hint(""))
        r.check_keys(w, wkey, ("speed_mps", "towards_deg", "from_deg"), ("speed_mps",))
        speed = r.number(w["speed_mps"], join_key(wkey, "speed_mps"))
        if speed < 0.0:
            raise r.error(join_key(wkey, "speed_mps"), f"expected >= 0 m/s, got {speed!r}")
        h = direction_value(r, w, wkey)
        ned = (speed * math.cos(h), speed * math.sin(h))
    return PriorSection(
        wind_ned_mps=ned,
        wind_from_truth=from_truth,
        wind_from_forecast=forecast,
        airspeed_h_mps=speeds["airspeed_h_mps"],
        sink_rate_mps=speeds["sink_rate_mps"],
    )


_GUIDANCE_COMMON_KEYS = ("law", "assumed_wind_towards_deg", "assumed_wind_from_deg")


def law_allowed(name: str, plugins: Sequence[str]) -> bool:
    """A law outside dropsim named in a file loads only from a module the command line
    allowed, or as an installed entry point (a scenario never imports code by itself)."""
    module = name.partition(":")[0]
    return module in plugins or name in entry_point_laws().values()


def guidance_section(
    r: FieldReader, node: Any, key: str, plugins: Sequence[str]
) -> tuple[str, Any, float | None]:
    """(law name, its parameters, assumed wind direction towards [rad] or ``None`` when the
    file does not give one) of ``guidance:``."""
    m = r.mapping(node, key, optional=True)
    law = "slegers2011"
    if "law" in m:
        law = r.string(m["law"], join_key(key, "law"))
        if ":" in law and not law_allowed(law, plugins):
            module = law.partition(":")[0]
            raise r.error(
                join_key(key, "law"),
                f"{law!r} is code outside dropsim, and a scenario file does not import code "
                f"by itself: allow it with --plugin {module}, or install it as an entry point "
                "of the group dropsim.guidance_laws",
            )
    try:
        cls = guidance_law(law)
    except ValueError as exc:
        raise r.error(join_key(key, "law"), str(exc).removeprefix("law: ")) from None
    heading: float | None = None  # not given: the forecast's, decided by the caller
    if any(k in m for k in ("assumed_wind_towards_deg", "assumed_wind_from_deg")) or (
        "assumed_wind_heading_deg" in m
    ):
        heading = direction_value(r, m, key, "assumed_wind_")
    params = dataclass_section(r, cls.Params, m, key, extra=_GUIDANCE_COMMON_KEYS)
    return law, params, heading


def guidance_keys(cls: type) -> list[str]:
    """Every key of a ``guidance`` section flown by the law class ``cls``."""
    return section_keys(cls.Params, extra=_GUIDANCE_COMMON_KEYS)  # type: ignore[attr-defined]
