"""dropsim's cached kernels loaded without numba's target refresh (dropsim._numba_cache):
the same results as numba's own loading, the refresh really skipped, and every function the
light way cannot serve loaded numba's way."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from dropsim import _numba_cache

# Runs the plant's kernels and the navigator's step (loaded from numba's cache) and prints
# their outputs' bits, whether numba's refresh ran (it imports numba.np.arraymath) and the
# loader's state.
_KERNELS = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    from dropsim import _numba_cache
    from dropsim.truth import dynamics
    from dropsim.truth.parafoil import PARAFOIL_VARIANTS
    from dropsim.truth.plant_inputs import WindTable

    plant = dynamics.Plant(PARAFOIL_VARIANTS["slegers2011"])
    # n, e, d, phi, theta, psi, u, v, w, p, q, r
    x = np.array([-760.0, 3.0, -700.0, 0.05, 0.04, 0.3, 6.6, 0.1, 2.1, 0.02, -0.01, 0.03])
    d = plant.rhs(x, 0.2, np.array([3.0, -1.0, 0.0]), 0.1)
    wind = WindTable(np.array([0.0, 300.0, 800.0]), np.array([4.0, 5.0, 6.5]),
                     np.array([0.0, -1.0, 0.5]))
    states, n = plant.propagate(x, 0.3, 200, 0.05, wind)
    out = [v.hex() for v in [*d.tolist(), *states[: n + 1].ravel().tolist()]]
    print(json.dumps({"bits": out, "refreshed": "numba.np.arraymath" in sys.modules,
                      "state": _numba_cache.state()}))
    """
)


def _run(script: str, **env: str) -> dict[str, object]:
    done = subprocess.run(
        [sys.executable, "-c", script], env={**os.environ, **env}, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr[-2000:]
    result: dict[str, object] = json.loads(done.stdout.splitlines()[-1])
    return result


def test_light_loading_gives_numbas_results_and_skips_the_refresh() -> None:
    _run(_KERNELS)  # compiles into numba's cache if it is cold
    light = _run(_KERNELS)
    full = _run(_KERNELS, DROPSIM_NUMBA_FULL_LOAD="1")
    assert light["state"] == "installed"
    assert full["state"] == "off (DROPSIM_NUMBA_FULL_LOAD)"
    assert light["refreshed"] is False
    assert full["refreshed"] is True
    assert light["bits"] == full["bits"]
    assert len(light["bits"]) > 12 * 100  # type: ignore[arg-type]


# A module posing as one of dropsim's (its functions' __module__ says "dropsim.") with a
# kernel that hashes a string: numba registers the hash secret's symbol with LLVM only in
# its refresh, so this kernel is loaded the full way (the refresh runs), the other one not.
_HASHING = textwrap.dedent(
    """
    __name__ = "dropsim.fake_kernels"
    import numba

    @numba.njit(cache=True)
    def string_hash(s):
        return hash(s)

    @numba.njit(cache=True)
    def plain(x):
        return 2.0 * x
    """
)

_CALLER = textwrap.dedent(
    """
    import json, sys
    sys.path.insert(0, {folder!r})
    from dropsim import _numba_cache
    _numba_cache.install()
    import fake_kernels
    sys.modules["dropsim.fake_kernels"] = fake_kernels  # where numba's cache looks it up
    print(json.dumps({{"hash": fake_kernels.string_hash("drop") == hash("drop"),
                      "plain": fake_kernels.plain(1.5),
                      "module": fake_kernels.plain.py_func.__module__,
                      "refreshed": "numba.np.arraymath" in sys.modules}}))
    """
)


def test_a_kernel_needing_the_refresh_is_loaded_numbas_way(tmp_path: Path) -> None:
    (tmp_path / "fake_kernels.py").write_text(_HASHING)
    script = _CALLER.format(folder=str(tmp_path))
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONHASHSEED": "0"}
    compiled = _run(script, **env)
    loaded = _run(script, **env)
    assert list((tmp_path / "cache").rglob("*.nbi"))  # both kernels were cached
    assert (
        compiled
        == loaded
        == {
            "hash": True,
            "plain": 3.0,
            "module": "dropsim.fake_kernels",
            "refreshed": True,  # the string hash's load refreshed the target
        }
    )


def test_the_symbol_check_of_a_payload() -> None:
    code = b"\x7fELF ... _numba_hashsecret_siphash_k0 ..."
    assert _numba_cache._names_refresh_only_symbol([("lib", "object", (code, b"bitcode"))])
    assert not _numba_cache._names_refresh_only_symbol([("lib", "object", (b"sin", b"cos"))])
    # a payload of another shape than numba 0.68's: loaded the full way
    assert _numba_cache._names_refresh_only_symbol([("lib", "object")])
    assert _numba_cache._names_refresh_only_symbol(None)


def test_install_is_idempotent_and_says_its_state() -> None:
    first = _numba_cache.install()
    assert _numba_cache.install() == first == _numba_cache.state()
    assert first == "installed" or first.startswith("off (")
