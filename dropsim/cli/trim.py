"""``dropsim trim``: steady glide, steady turns and the MPC's roll/yaw model of a parafoil."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from dropsim.cli._common import fail

if TYPE_CHECKING:
    from dropsim.truth.parafoil import ParafoilParams


def _brakes(text: str) -> tuple[float, ...]:
    values = []
    for item in text.split(","):
        try:
            value = float(item)
        except ValueError:
            fail(f"--brake: expected numbers separated by commas, got {item.strip()!r}")
        if not (-1.0 <= value <= 1.0) or value == 0.0:
            fail(f"--brake: expected deflections delta_a/d in [-1, 1], not 0, got {item!r}")
        values.append(value)
    return tuple(values)


_ParafoilOption = Annotated[
    Path | None,
    typer.Option(help="Parafoil YAML file (default: the paper's 2.3 kg system)."),
]

_VariantOption = Annotated[
    str,
    typer.Option(help="Named parafoil variant when no file is given."),
]

_SampleTimeOption = Annotated[
    float, typer.Option(help="Sample time of the discrete roll/yaw model (s).")
]

_BrakeOption = Annotated[
    str,
    typer.Option(help="Asymmetric deflections delta_a/d of the steady turns, e.g. 0.2,0.42,1."),
]


def trim(
    parafoil: _ParafoilOption = None,
    variant: _VariantOption = "slegers2011",
    sample_time: _SampleTimeOption = 0.5,
    brake: _BrakeOption = "0.25,0.5,1.0",
) -> None:
    """Print the trim glide, steady turns and the discrete roll/yaw model."""
    import numpy as np

    from dropsim.truth import trim as trim_analysis

    deflections = _brakes(brake)
    source = str(parafoil) if parafoil is not None else variant
    v = _vehicle(parafoil, variant, sample_time, deflections)
    try:
        ad, bd = trim_analysis.linearize_roll_yaw(v.params, sample_time)
    except (RuntimeError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        fail(f"{source}: the roll/yaw model cannot be computed ({exc})")
    for s in v.turns:
        figures = (s.turn_rate_radps, s.radius_m, s.Vh_mps, s.sink_rate_mps, s.sideslip_rad)
        if not all(math.isfinite(f) for f in figures):
            fail(f"{source}: no steady turn at delta_a/d = {s.delta_a:g} (the turn is not finite)")
    if not (np.all(np.isfinite(ad)) and np.all(np.isfinite(bd))):
        fail(f"{source}: the roll/yaw model is not finite")
    for w in (*v.notes, *trim_analysis.vehicle_warnings(v.params, v.trim, v.turns)):
        print(f"dropsim: warning: {source}: {w}", file=sys.stderr)
    for line in _lines(v, source, sample_time, ad, bd):
        print(line)


@dataclass(frozen=True)
class _Vehicle:
    """A parafoil, where it came from, its trim glide and its steady turns."""

    params: ParafoilParams
    trim: Any
    turns: tuple[Any, ...]
    notes: tuple[str, ...] = ()
    base: str | None = None
    inherited: tuple[str, ...] = ()


def _vehicle(
    parafoil: Path | None, variant: str, sample_time: float, deflections: tuple[float, ...]
) -> _Vehicle:
    """Read the parafoil (the file, or the named variant) and fly its trim and turns; a
    one-line error (exit 2) names the file and what is wrong."""
    from dropsim.sim import MAX_CONTROL_PERIOD_S
    from dropsim.truth import trim as trim_analysis
    from dropsim.truth.parafoil import parafoil_by_name

    try:
        origin: tuple[tuple[str, ...], str | None, tuple[str, ...]] = ((), None, ())
        if parafoil is not None:
            from dropsim.io.sections.vehicle import read_parafoil

            vehicle = read_parafoil(parafoil)
            params = vehicle.params
            origin = (vehicle.warnings, vehicle.base, vehicle.inherited)
        else:
            params = parafoil_by_name(variant)
        if not 0.0 < sample_time <= MAX_CONTROL_PERIOD_S:
            raise ValueError(
                f"--sample-time: expected 0 < T <= {MAX_CONTROL_PERIOD_S:g} s, got {sample_time!r}"
            )
        t = trim_analysis.trim(params)
        turns = tuple(trim_analysis.steady_turn(params, da) for da in deflections)
    except (ValueError, trim_analysis.TrimError) as exc:
        where = f"{parafoil}: " if parafoil is not None and str(parafoil) not in str(exc) else ""
        fail(f"{where}{exc}")
    except RuntimeError as exc:  # no steady glide: bad input, as `validate` reports it
        source = str(parafoil) if parafoil is not None else f"variant {variant}"
        fail(f"{source}: no steady glide ({exc})")
    return _Vehicle(params, t, turns, *origin)


def _lines(v: _Vehicle, source: str, sample_time: float, ad: Any, bd: Any) -> list[str]:
    """The trim glide, the steady turns and the discrete roll/yaw model, as printed."""
    import numpy as np

    params, t = v.params, v.trim
    lines = [f"Parafoil: {source} (m = {params.mass_kg:g} kg, S = {params.canopy_area_m2:g} m^2)"]
    if v.base is not None:
        listed = ", ".join(v.inherited) if v.inherited else "none"
        lines.append(f"  base {v.base}; inherited keys: {listed}")
    lines += [
        f"Trim glide (delta_a = 0, still air, rho = {params.air_density_kgpm3:.3f} kg/m^3)",
        f"  Vh            {t.Vh_mps:8.3f} m/s",
        f"  Vv            {t.Vv_mps:8.3f} m/s",
        f"  |Va|          {t.airspeed_mps:8.3f} m/s",
        f"  glide ratio   {t.glide_ratio:8.3f}",
        f"  alpha         {math.degrees(t.alpha_rad):8.2f} deg",
        f"  theta         {math.degrees(t.theta_rad):8.2f} deg",
        "",
        "Steady turns (60 s from trim, averaged over the last 10 s)",
        "  delta_a/d  rate[deg/s]  radius[m]  Vh[m/s]  sink[m/s]  bank[deg]  beta[deg]",
    ]
    lines += [
        f"  {s.delta_a:9.2f}  {math.degrees(s.turn_rate_radps):11.2f}  {s.radius_m:9.1f}  "
        f"{s.Vh_mps:7.2f}  {s.sink_rate_mps:9.2f}  {math.degrees(s.bank_rad):9.2f}  "
        f"{math.degrees(s.sideslip_rad):9.2f}"
        for s in v.turns
    ]
    lines += [
        "",
        f"Discrete roll/yaw model x = [phi, psi, p, r], T = {sample_time:g} s (cf. eq. 35)",
        "  input: normalised brake delta_a/d (the paper's eq. 35 B is about 0.221 x this B)",
    ]
    with np.printoptions(precision=4, suppress=True, floatmode="fixed", sign=" "):
        lines += [f"  A[{i}] = {ad[i]}   B[{i}] = {bd[i]: .4f}" for i in range(4)]
    return lines
