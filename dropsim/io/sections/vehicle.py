"""The ``parafoil`` section and vehicle files, and the guidance values derived from the vehicle.

A vehicle is a named parameter set, a vehicle file, or a mapping of keys over a base; every
key is listed in ``docs/reference/vehicle.md``. :func:`derive_guidance` and
:func:`derived_guidance` fill in the pattern values a scenario's guidance leaves out.
"""

from __future__ import annotations

import contextvars
import dataclasses
import math
import os
import posixpath
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dropsim.gnc.guidance.derived import (
    DERIVED_GUIDANCE,
    TURN_BRAKE_FRACTIONS,
    DerivedPattern,
    choose_pattern,
    derive_pattern,
)
from dropsim.io.fields import (
    FieldReader,
    ScenarioError,
    check_schema_version,
    dataclass_values,
    describe_value,
    field_keys,
    init_fields,
    join_key,
    read_yaml,
    short_repr,
    yaml_name,
)
from dropsim.io.safe_yaml import (
    MAX_FILE_BYTES,
    YamlFileError,
    cut,
    parse_yaml,
    read_text_file,
)
from dropsim.io.sections.placement import Placement
from dropsim.truth.parafoil import (
    PARAFOIL_VARIANTS,
    POSITION_FIELDS,
    REQUIRED_FIELDS,
    MassPart,
    ParafoilParams,
    combine_parts,
)
from dropsim.truth.wind import (
    ProfileWind,
    RampWind,
)


@dataclasses.dataclass(frozen=True)
class VehicleFile:
    """A parafoil as read from a file or a scenario's ``parafoil`` section.

    Attributes
    ----------
    params : ParafoilParams
    base : str or None
        The named variant or file it builds on (``None``: complete on its own).
    inherited : tuple of str
        The required keys it takes from its base (YAML names).
    warnings : tuple of str
        One line each, ``<key>: <why it is probably wrong>``.
    """

    params: ParafoilParams
    base: str | None = None
    inherited: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()


_PARTS = ("payload", "canopy")
_INERTIA_KEYS = ("Ixx_kgm2", "Iyy_kgm2", "Izz_kgm2", "Ixz_kgm2")
#: The share a base's mass may move by before keeping its inertia earns a warning.
MASS_OVERRIDE_WARNING = 0.10


def _parafoil_variant(r: FieldReader, name: Any, key: str) -> ParafoilParams:
    if isinstance(name, str) and name in PARAFOIL_VARIANTS:
        return PARAFOIL_VARIANTS[name]
    valid = ", ".join(sorted(PARAFOIL_VARIANTS))
    raise r.error(key, f"unknown parafoil variant {short_repr(name)} (expected one of: {valid})")


def _part(r: FieldReader, node: Any, key: str) -> MassPart:
    m = r.mapping(node, key)
    allowed = ("mass_kg", "x_m", "z_m", "box_m", *_INERTIA_KEYS)
    r.check_keys(m, key, allowed, ("mass_kg", "z_m"))
    values = {k: r.number(v, join_key(key, k)) for k, v in m.items() if k != "box_m"}
    fields = {k: join_key(key, k) for k in allowed}
    if "box_m" in m:
        if any(k in m for k in _INERTIA_KEYS):
            raise r.error(join_key(key, "box_m"), "give either box_m or the inertia keys, not both")
        edges = m["box_m"]
        if not isinstance(edges, list) or len(edges) != 3:
            raise r.error(
                join_key(key, "box_m"), f"expected [x, y, z] in m, got {describe_value(edges)}"
            )
        size = tuple(r.number(e, join_key(key, "box_m")) for e in edges)
        return r.build(key, lambda: MassPart.box(size_m=size, **values), fields)
    return r.build(key, lambda: MassPart(**values), fields)


def _parts(r: FieldReader, node: Any, key: str) -> tuple[float, float, float, Any]:
    m = r.mapping(node, key)
    r.check_keys(m, key, _PARTS, _PARTS)
    return combine_parts(tuple(_part(r, m[k], join_key(key, k)) for k in _PARTS))


def _parafoil_mapping(
    r: FieldReader, node: Mapping[str, Any], key: str, *, allow_file: bool
) -> VehicleFile:
    extra = ["base", "parts", "file"] if allow_file else ["name", "description", "base", "parts"]
    if not allow_file:
        extra.insert(0, "schema_version")
    if "variant" in node:
        raise r.error(
            join_key(key, "variant"), "renamed: name the parameter set to start from with base:"
        )
    values = dataclass_values(r, ParafoilParams, node, key, extra=extra, require_all=False)
    if "base" in node and "file" in node:
        raise r.error(join_key(key, "file"), "give either base or file, not both")
    base, base_name = _base_of(r, node, key)
    for k in ("name", "description"):
        if k in node:
            r.string(node[k], join_key(key, k))
    given = {yaml_name(f)[0] for f in values}
    if "parts" in node:
        given |= _mass_from_parts(r, node, key, values)
    required = [yaml_name(f)[0] for f in REQUIRED_FIELDS]
    missing = [k for k in required if k not in given]
    if base is None and missing:
        raise r.error(
            key,
            f"missing required keys: {', '.join(missing)} (give them, or name a parameter set "
            "to start from, e.g. base: slegers2011)",
        )
    start = base if base is not None else ParafoilParams()
    params = r.build(
        key,
        lambda: dataclasses.replace(start, **values),
        field_keys(ParafoilParams, key),
    )
    return VehicleFile(
        params=params,
        base=base_name,
        inherited=tuple(missing) if base is not None else (),
        warnings=_mass_warnings(node, key, base, params),
    )


def _base_of(
    r: FieldReader, node: Mapping[str, Any], key: str
) -> tuple[ParafoilParams | None, str | None]:
    """The parameter set ``base:`` or ``file:`` names, and that name (``None``: none)."""
    base: ParafoilParams | None = None
    base_name: str | None = None
    for k in ("base", "file"):
        if k in node:
            name = r.string(node[k], join_key(key, k))
            if k == "base" and name in PARAFOIL_VARIANTS:
                base = PARAFOIL_VARIANTS[name]
            elif name.endswith((".yaml", ".yml")):
                base = _parafoil_file(r, name, join_key(key, k)).params
            else:
                base = _parafoil_variant(r, name, join_key(key, k))
            base_name = name
    return base, base_name


def _mass_from_parts(
    r: FieldReader, node: Mapping[str, Any], key: str, values: dict[str, Any]
) -> set[str]:
    """Set the mass, inertia and positions of ``values`` from ``parts:``; the keys it gives."""
    clash = [k for k in ("mass_kg", *_INERTIA_KEYS) if k in node]
    if clash:
        raise r.error(
            join_key(key, clash[0]),
            "give the mass and inertia either as parts or as mass_kg and I.._kgm2, not both",
        )
    unplaced = [k for k in ("xBM_m", "zBM_m") if k not in node]
    if unplaced:
        raise r.error(
            join_key(key, unplaced[0]),
            "missing: with parts every position is from the parts' reference point, so "
            "the apparent-mass centre must be given too",
        )
    mass, x_cg, z_cg, inertia = _parts(r, node["parts"], join_key(key, "parts"))
    values.update(
        mass_kg=mass,
        Ixx_kgm2=float(inertia[0, 0]),
        Iyy_kgm2=float(inertia[1, 1]),
        Izz_kgm2=float(inertia[2, 2]),
        Ixz_kgm2=float(inertia[0, 2]),
    )
    for f in POSITION_FIELDS:  # from the reference point to the mass centre
        if f in values:
            values[f] -= x_cg if f.startswith("x") or "_x_" in f else z_cg
    return {"mass_kg", *_INERTIA_KEYS}


def _mass_warnings(
    node: Mapping[str, Any], key: str, base: ParafoilParams | None, params: ParafoilParams
) -> tuple[str, ...]:
    """A warning when the mass moved far from the base's while the base's inertia is kept."""
    if (
        base is not None
        and "mass_kg" in node
        and not any(k in node for k in _INERTIA_KEYS)
        and abs(params.mass_kg / base.mass_kg - 1.0) > MASS_OVERRIDE_WARNING
    ):
        change = params.mass_kg / base.mass_kg - 1.0
        return (
            f"{join_key(key, 'mass_kg')}: {change:+.0%} from the base's {base.mass_kg:g} kg with "
            "the base's inertia kept (give Ixx_kgm2 .. Ixz_kgm2, or the mass as parts)",
        )
    return ()


#: The vehicle files being read, outermost first: a ``base:`` naming one of them is a cycle.
_VEHICLES_BEING_READ: contextvars.ContextVar[tuple[str, ...]] = contextvars.ContextVar(
    "vehicles_being_read", default=()
)
#: Most vehicle files in one chain of ``base:`` references.
MAX_BASE_DEPTH = 16


def _parafoil_file(r: FieldReader, rel: str, key: str) -> VehicleFile:
    """The parafoil file named at ``key``: a problem with the file as a whole (missing, not a
    regular file, too large, not YAML) is reported by the scenario at that key; a file that
    is its own base, directly or through others, is refused here."""
    path = Path(rel) if Path(rel).is_absolute() else r.base_dir / rel
    chain = _VEHICLES_BEING_READ.get()
    if os.path.realpath(path) in chain:
        files = [*chain[chain.index(os.path.realpath(path)) :], os.path.realpath(path)]
        loop = " -> ".join(cut(Path(f).name, 80) for f in files)
        what = "names itself" if len(files) == 2 else f"closes a cycle of bases ({loop})"
        raise r.error(
            key,
            f"{cut(str(path), 200)}: the vehicle {what}; a base must be a parameter set "
            "or another vehicle file",
        )
    if len(chain) >= MAX_BASE_DEPTH:
        raise r.error(key, f"more than {MAX_BASE_DEPTH} vehicle files in one chain of bases")
    path, text = r.inputs.read_text(
        r, rel, key, max_bytes=MAX_FILE_BYTES, what="parafoil file", limit=_YAML_LIMIT
    )
    name = r.inputs.name_of(rel, r.rel_dir)
    inner = FieldReader(
        str(path),
        path.parent,
        r.inputs,
        rel_dir=posixpath.dirname(name),
        scope=f"{r.scope}{key}:",
    )
    try:
        return _vehicle(inner, text)
    except ScenarioError as exc:
        if exc.path != str(path) or (exc.key and not exc.key.startswith("line ")):
            raise  # a key inside the parafoil file: that file names it
        where = f" at {exc.key}" if exc.key else ""
        raise r.error(key, f"parafoil file {cut(str(path), 200)}{where}: {exc.reason}") from None


#: The bound of a YAML input file, as its messages name it.
_YAML_LIMIT = "dropsim.io.safe_yaml.MAX_FILE_BYTES"


def _vehicle(r: FieldReader, text: str) -> VehicleFile:
    """A vehicle file's text read by ``r`` (whose display is the file)."""
    try:
        data = parse_yaml(text)
    except YamlFileError as exc:
        raise r.error(exc.where, exc.reason) from None
    top = r.mapping(data, "")
    check_schema_version(r, top)
    token = _VEHICLES_BEING_READ.set((*_VEHICLES_BEING_READ.get(), os.path.realpath(r.display)))
    try:
        vehicle = _parafoil_mapping(r, top, "", allow_file=False)
    finally:
        _VEHICLES_BEING_READ.reset(token)
    _check_glides(r, vehicle.params, "")
    return vehicle


def parafoil_section(r: FieldReader, node: Any, key: str) -> VehicleFile:
    if node is None:
        return VehicleFile(PARAFOIL_VARIANTS["slegers2011"], base="slegers2011")
    if isinstance(node, str):
        if node in PARAFOIL_VARIANTS:
            return VehicleFile(PARAFOIL_VARIANTS[node], base=node)
        if node.endswith((".yaml", ".yml")):
            return _parafoil_file(r, node, key)
        valid = ", ".join(sorted(PARAFOIL_VARIANTS))
        raise r.error(
            key,
            f"unknown parafoil variant {short_repr(node)} (expected one of: {valid}; "
            "or a file ending in .yaml)",
        )
    return _parafoil_mapping(r, r.mapping(node, key), key, allow_file=True)


def read_parafoil(path: str | Path) -> VehicleFile:
    """Read a vehicle (parafoil) file, with what it inherits and its warnings.

    The file holds ``schema_version: 1``, optionally ``name`` and ``description``, and
    either every required key (:data:`~dropsim.truth.parafoil.REQUIRED_FIELDS`, YAML names)
    or ``base:`` (a named parameter set or another vehicle file) whose values it takes for
    the keys it leaves out. ``parts: {payload: .., canopy: ..}`` may replace ``mass_kg`` and
    the inertia. Every key is listed in ``docs/reference/vehicle.md``.

    Raises
    ------
    ScenarioError
        Naming the file and key; also when the vehicle has no plausible, stable trim glide.
    """
    p = Path(path)
    r = FieldReader(str(p), p.parent)
    try:
        text = read_text_file(p, what="YAML file")
    except YamlFileError as exc:
        raise r.error(exc.where, exc.reason) from None
    return _vehicle(r, text)


def _check_glides(r: FieldReader, params: ParafoilParams, key: str) -> None:
    from dropsim.truth.trim import TrimError, trim

    try:
        trim(params)
    except TrimError as exc:
        raise r.error(key or "trim", str(exc)) from None


def load_parafoil(path: str | Path) -> ParafoilParams:
    """Read a parafoil file (see :func:`read_parafoil`).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    ParafoilParams

    Raises
    ------
    ScenarioError
        Naming the file and key.
    """
    return read_parafoil(path).params


def parafoil_provenance(path: str | Path) -> VehicleFile:
    """The vehicle of a scenario file with its base, inherited keys and warnings."""
    p = Path(path)
    data, _ = read_yaml(p)
    r = FieldReader(str(p), p.parent)
    top = r.mapping(data, "")
    return parafoil_section(r, top.get("parafoil"), "parafoil")


# -- guidance geometry from the vehicle ---------------------------------------------------------


def derive_guidance(
    parafoil: ParafoilParams,
    release_altitude_m: float,
    wind: RampWind | ProfileWind,
    assumed_towards_rad: float,
) -> DerivedPattern:
    """The pattern's values from the vehicle, the release and the forecast
    (:func:`dropsim.gnc.guidance.derived.derive_pattern`, docs/model/guidance.md).

    The forecast is the scenario's wind before any turn initiation point (a section 6 ramp
    is its W aloft), resolved along and across the assumed wind direction the target frame
    is laid on.

    Raises
    ------
    TrimError
        If the vehicle has no trim glide or no steady turn at the planned brake.
    """
    from dropsim.truth.trim import steady_turn, trim

    glide = trim(parafoil)
    alt, north, east = wind.arrays(None)
    c, s = math.cos(assumed_towards_rad), math.sin(assumed_towards_rad)
    vh = float(glide.Vh_mps)
    candidates = []
    for brake in TURN_BRAKE_FRACTIONS:
        derived = derive_pattern(
            Vh_mps=vh,
            Vv_mps=float(glide.Vv_mps),
            turn_radius_m=float(steady_turn(parafoil, brake).radius_m),
            release_altitude_m=release_altitude_m,
            altitude_m=alt,
            W_mps=-(north * c + east * s),  # eq. (2): negative when the air moves towards +x
            W_cross_mps=-north * s + east * c,
        )
        candidates.append(dataclasses.replace(derived, turn_brake=brake))
    return choose_pattern(candidates, vh, release_altitude_m)


def derived_guidance(
    r: FieldReader,
    node: Any,
    guidance: Any,
    parafoil: ParafoilParams,
    place: Placement,
    wind: RampWind | ProfileWind,
    assumed_towards_rad: float,
) -> tuple[Any, tuple[str, ...]]:
    """The guidance parameters with the pattern values the ``guidance`` section (``node``)
    leaves out derived from the vehicle (:func:`derive_guidance`), and the note that says
    so (none when the section gives them all)."""
    given = r.mapping(node, "guidance", optional=True)
    law_fields = {f.name for f in init_fields(type(guidance))}
    absent = [k for k in DERIVED_GUIDANCE if k in law_fields and k not in given]
    if not absent:
        return guidance, ()
    from dropsim.truth.trim import TrimError

    try:
        derived = derive_guidance(parafoil, place.release_altitude_m, wind, assumed_towards_rad)
    except TrimError as exc:
        raise r.error("parafoil", str(exc)) from None
    chosen: dict[str, Any] = {k: getattr(derived, k) for k in absent}
    guidance = r.build(
        "guidance",
        lambda: dataclasses.replace(guidance, **chosen),
        field_keys(type(guidance), "guidance"),
    )
    note = (
        "guidance derived from the vehicle (not set in the scenario): "
        + ", ".join(f"{k} {v:.4g}" for k, v in chosen.items())
        + f" ({derived.reason()})"
    )
    return guidance, (note,)


#: The text of the generated key reference (``docs/reference/scenario-keys.md``) for the
#: keys of this section that no parameter dataclass mirrors: (section, key) -> (type,
#: default, description); section "" is the top level, "dist:<name>" a distribution's.
KEY_DOCS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("parafoil", "base"): (
        "variant or file",
        "none (every required key given)",
        (
            "The parameter set the listed keys change: a variant name or a parafoil file "
            "(relative to the scenario, ending in `.yaml`). The old name `variant` is refused."
        ),
    ),
    ("parafoil", "file"): (
        "path",
        "none",
        "A parafoil file to start from (relative to the scenario), instead of `base`.",
    ),
    ("vehicle", "schema_version"): (
        "int",
        "required",
        "Version of the file format; this dropsim reads 1.",
    ),
    ("vehicle", "name"): (
        "str",
        "none",
        "Name of the vehicle.",
    ),
    ("vehicle", "description"): (
        "str",
        "none",
        "Free text.",
    ),
    ("vehicle", "parts"): (
        "mapping",
        "none",
        (
            "Instead of `mass_kg` and the inertia keys: `payload` and `canopy`, each with "
            "`mass_kg` [kg], its centre `x_m`, `z_m` [m] from a reference point of your choice,"
            " and `box_m` (solid cuboid edges [m]), `Ixx_kgm2`..`Ixz_kgm2` [kg m²] about its "
            "own centre, or neither (a point mass). Every position in the file is then measured"
            " from that point ([parts](vehicle.md#parts))."
        ),
    ),
    ("vehicle", "base"): (
        "variant or file",
        "none (every required key given)",
        (
            "The parameter set the listed keys change: a variant name or another parafoil file "
            "(relative to this one, ending in `.yaml`). The old name `variant` is refused."
        ),
    ),
}
