"""The ``guidance`` section (the law and its parameters) and the ``prior`` section (what the
flight software is told of the wind and its own speeds)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

from dropsim.errors import ParameterError
from dropsim.gnc.guidance import GuidanceLaw, ResolvedLaw, entry_point_laws, resolve_law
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
) -> tuple[ResolvedLaw, Any, float | None]:
    """(the law, resolved once here, its parameters, assumed wind direction towards [rad]
    or ``None`` when the file does not give one) of ``guidance:``."""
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
        resolved = resolve_law(law)
    except ParameterError as exc:
        raise r.error(join_key(key, "law"), exc.reason) from None
    heading: float | None = None  # not given: the forecast's, decided by the caller
    if any(k in m for k in ("assumed_wind_towards_deg", "assumed_wind_from_deg")) or (
        "assumed_wind_heading_deg" in m
    ):
        heading = direction_value(r, m, key, "assumed_wind_")
    params = dataclass_section(r, resolved.cls.Params, m, key, extra=_GUIDANCE_COMMON_KEYS)
    return resolved, params, heading


def guidance_keys(cls: type[GuidanceLaw]) -> list[str]:
    """Every key of a ``guidance`` section flown by the law class ``cls``."""
    return section_keys(cls.Params, extra=_GUIDANCE_COMMON_KEYS)


#: The text of the generated key reference (``docs/reference/scenario-keys.md``) for the
#: keys of this section that no parameter dataclass mirrors: (section, key) -> (type,
#: default, description); section "" is the top level, "dist:<name>" a distribution's.
KEY_DOCS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("guidance", "law"): (
        "str",
        "`slegers2011`",
        (
            "The guidance law ([guidance laws](../model/guidance-laws.md)); the other "
            "`guidance` keys are its parameters, listed here for the default law."
        ),
    ),
    ("guidance", "assumed_wind_towards_deg"): (
        "float",
        "the forecast's",
        (
            "Direction the prevailing wind is assumed to blow **towards**, clockwise from north"
            " [deg]; it orients the energy-management box and the target frame ([target "
            "frame](../model/guidance.md#target-frame)). Default: the direction of the "
            "scenario's wind at the release altitude."
        ),
    ),
    ("guidance", "assumed_wind_from_deg"): (
        "float",
        "the forecast's",
        ("The same, as the meteorological direction it blows **from** [deg]; give one of the two."),
    ),
    ("prior", "wind"): (
        "choice or mapping",
        "`forecast`",
        (
            "The wind the flight software starts from: `forecast` (the scenario's wind at the "
            "release altitude), `calm`, `true_wind` (the drop's true wind, an exact forecast), "
            "or `{speed_mps, towards_deg}` (or `from_deg`)."
        ),
    ),
    ("prior", "airspeed_h_mps"): (
        "float or null",
        "null",
        (
            "Vh the flight software plans with before it has measured it [m/s]; null: the "
            "parafoil's trim glide."
        ),
    ),
    ("prior", "sink_rate_mps"): (
        "float or null",
        "null",
        "Vv likewise [m/s]; null: the trim glide.",
    ),
    ("prior.wind", "speed_mps"): (
        "float",
        "0",
        "Forecast wind speed [m/s], >= 0.",
    ),
    ("prior.wind", "towards_deg"): (
        "float",
        "one of the two",
        "Direction the prior wind blows **towards**, clockwise from north [deg].",
    ),
    ("prior.wind", "from_deg"): (
        "float",
        "one of the two",
        "Direction it blows **from** (meteorological) [deg].",
    ),
}
