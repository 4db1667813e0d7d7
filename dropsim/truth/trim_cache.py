"""Solved trim glides kept on disk, so that a process need not import ``scipy.optimize``.

:func:`dropsim.truth.trim.trim` finds the steady glide with MINPACK's hybrid method
(``scipy.optimize.root``); importing ``scipy.optimize`` costs a one-drop run about 0.3 s. The
root the search converges to is a pure function of what this module writes into its key:

- the vehicle's parameters, every field exactly (floats as ``float.hex``), and the brake;
- the source of the plant and of the trim (every module of :mod:`dropsim.truth`, and
  ``dropsim/_fixed_order.py``), by content;
- the versions of Python, numpy, scipy, numba and llvmlite;
- the C library's math functions and the CPU numba compiles for
  (:func:`dropsim._numerics.libm`, :func:`dropsim._numerics.numba_target`).

Each solved glide is one small JSON file, ``trim-<sha256 of the key>.json``, holding the key
itself and the three unknowns of the search (u, w, theta) as ``float.hex``: the very bits the
search returned. :func:`load` hands them back only when the file's key equals the one asked
for; a missing, unreadable, corrupt or foreign file is a miss, and the caller solves (and
:func:`store` writes the file anew, atomically). Nothing else of the trim is stored: the
state, speeds and stability checks are recomputed from the solution every time.

Every trim reads the cache; only the vehicles a scenario names are written to it
(``trim(..., store=True)``, :class:`dropsim.scenario.Scenario`): a campaign that disperses
the vehicle's mass solves a new vehicle for every drop, and those are not kept. The folder
is ``$DROPSIM_CACHE_DIR/trims`` if that is set, else ``$XDG_CACHE_HOME/dropsim/trims``
(``~/.cache/dropsim/trims``). ``DROPSIM_NO_TRIM_CACHE=1`` turns the cache off. A folder that
cannot be written only costs the solve.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.util
import json
import math
import os
import sys
from pathlib import Path

from dropsim._atomic import atomic_write
from dropsim.truth.parafoil import ParafoilParams

#: Bumped when the key or the file's layout changes (old files then simply miss).
FORMAT = 1


def cache_dir() -> Path | None:
    """The folder of the solved trims, or ``None`` when the cache is turned off."""
    if os.environ.get("DROPSIM_NO_TRIM_CACHE"):
        return None
    root = os.environ.get("DROPSIM_CACHE_DIR")
    if root:
        return Path(root) / "trims"
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "dropsim" / "trims"


@functools.cache
def _environment() -> str:
    """What, beyond the vehicle, the search's bits depend on (computed once a process)."""
    import llvmlite
    import numba
    import numpy

    from dropsim import _numerics

    here = Path(__file__).resolve().parent
    sources = [*sorted(here.glob("*.py")), here.parent / "_fixed_order.py"]
    code = hashlib.sha256()
    for path in sources:
        code.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return "\n".join(
        [
            f"dropsim trim cache {FORMAT}",
            f"python {sys.version}",
            f"numpy {numpy.__version__}",
            f"scipy {_scipy_version()}",
            f"numba {numba.__version__}, llvmlite {llvmlite.__version__}",
            f"libm {_numerics.libm()}",
            f"numba target {_numerics.numba_target()}",
            f"code {code.hexdigest()}",
        ]
    )


def _scipy_version() -> str:
    # scipy's version file, read without importing scipy (what the cache is there to avoid)
    spec = importlib.util.find_spec("scipy")
    if spec is None or not spec.submodule_search_locations:
        return "not installed"
    version_file = Path(next(iter(spec.submodule_search_locations))) / "version.py"
    try:
        return hashlib.sha256(version_file.read_bytes()).hexdigest()
    except OSError:
        return "unknown"


def _exact(value: object) -> str:
    return value.hex() if isinstance(value, float) else repr(value)


def key(params: ParafoilParams, delta_s: float) -> str:
    """The cache key of the glide of ``params`` at the symmetric brake ``delta_s`` [-]."""
    fields = ", ".join(
        f"{f.name}={_exact(getattr(params, f.name))}" for f in dataclasses.fields(params)
    )
    return f"{_environment()}\nvehicle {fields}\ndelta_s {_exact(float(delta_s))}"


def _path(folder: Path, key_text: str) -> Path:
    return folder / f"trim-{hashlib.sha256(key_text.encode()).hexdigest()}.json"


def load(key_text: str) -> tuple[float, float, float] | None:
    """The solution (u [m/s], w [m/s], theta [rad]) stored under ``key_text``, or ``None``."""
    folder = cache_dir()
    if folder is None:
        return None
    try:
        entry = json.loads(_path(folder, key_text).read_text(encoding="utf-8"))
        if entry["key"] != key_text:
            return None
        u, w, theta = (float.fromhex(v) for v in entry["solution"])
    except (OSError, ValueError, KeyError, TypeError):  # missing, corrupt or foreign
        return None
    if not all(math.isfinite(v) for v in (u, w, theta)):
        return None
    return u, w, theta


def store(key_text: str, solution: tuple[float, float, float]) -> None:
    """Write ``solution`` to the cache folder under ``key_text`` (if the cache is on)."""
    folder = cache_dir()
    if folder is None:
        return
    text = json.dumps({"key": key_text, "solution": [v.hex() for v in solution]}, indent=1)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write(_path(folder, key_text), lambda f: f.write(text.encode("utf-8")))
    except OSError:  # a read-only or full disk: the next process solves again
        pass
