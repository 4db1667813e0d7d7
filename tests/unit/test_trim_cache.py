"""The cache of solved trim glides (dropsim.truth.trim_cache): the same bits as solving,
written atomically, a miss for any other vehicle, brake, code or environment, and a corrupt
or foreign file solved again."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from _support import ROOT

from dropsim.io.sections.vehicle import read_parafoil
from dropsim.truth import trim as trim_analysis
from dropsim.truth import trim_cache
from dropsim.truth.parafoil import PARAFOIL_VARIANTS, ParafoilParams

PAPER = PARAFOIL_VARIANTS["slegers2011"]
TOGLIA = read_parafoil(ROOT / "vehicles" / "toglia2010_paraglider.yaml").params
HEAVY = read_parafoil(ROOT / "vehicles" / "heavy_cargo_1555kg.yaml").params


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An empty cache folder of this test's own."""
    monkeypatch.setenv("DROPSIM_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("DROPSIM_NO_TRIM_CACHE", raising=False)
    return tmp_path / "trims"


@pytest.fixture
def solves(monkeypatch: pytest.MonkeyPatch) -> list[ParafoilParams]:
    """The vehicles the root search is run for (it is counted, not changed)."""
    calls: list[ParafoilParams] = []
    solve = trim_analysis._solve_glide

    def counted(params: ParafoilParams, delta_s: float, plant: object) -> tuple[float, ...]:
        calls.append(params)
        return solve(params, delta_s, plant)  # type: ignore[arg-type]

    monkeypatch.setattr(trim_analysis, "_solve_glide", counted)
    return calls


def _stored_trim(params: ParafoilParams, delta_s: float = 0.0) -> trim_analysis.Trim:
    return trim_analysis.trim(params, delta_s, store=True)


def _bits(t: trim_analysis.Trim) -> list[str]:
    values = [*t.state.tolist(), t.Vh_mps, t.Vv_mps, t.airspeed_mps, t.alpha_rad, t.theta_rad]
    return [float(v).hex() for v in [*values, t.glide_ratio]]


@pytest.mark.parametrize(
    ("params", "delta_s"), [(PAPER, 0.0), (PAPER, 0.5), (TOGLIA, 0.0), (HEAVY, 0.0)]
)
def test_a_cached_trim_is_the_solved_one_to_the_last_bit(
    cache: Path,
    solves: list[ParafoilParams],
    monkeypatch: pytest.MonkeyPatch,
    params: ParafoilParams,
    delta_s: float,
) -> None:
    """Solved (and stored), then read back from the file alone: every field identical."""
    solved = _stored_trim(params, delta_s)
    assert len(solves) == 1
    assert len(list(cache.glob("trim-*.json"))) == 1
    cached = _stored_trim(params, delta_s)
    assert len(solves) == 1  # from the file, not searched
    assert _bits(cached) == _bits(solved)
    monkeypatch.setenv("DROPSIM_NO_TRIM_CACHE", "1")  # the cache off: searched again
    assert _bits(_stored_trim(params, delta_s)) == _bits(solved)
    assert len(solves) == 2


def test_only_stored_trims_are_written_and_every_trim_reads(
    cache: Path, solves: list[ParafoilParams]
) -> None:
    """A drop's own vehicle (a dispersed mass) is solved, not written: a campaign of 10^5
    such drops leaves no 10^5 files. The scenario's vehicle, stored, is then read by every
    trim of it."""
    solved = trim_analysis.trim(PAPER)
    assert not cache.exists()
    _stored_trim(PAPER)
    assert len(solves) == 2
    assert _bits(trim_analysis.trim(PAPER)) == _bits(solved)
    assert len(solves) == 2


def test_another_vehicle_or_brake_is_a_miss(cache: Path, solves: list[ParafoilParams]) -> None:
    """The key holds every field exactly: the mass one ulp heavier is another vehicle (and
    another glide), as is another brake."""
    _stored_trim(PAPER)
    heavier = dataclasses.replace(PAPER, mass_kg=math.nextafter(PAPER.mass_kg, math.inf))
    assert trim_cache.key(heavier, 0.0) != trim_cache.key(PAPER, 0.0)
    assert trim_cache.key(PAPER, -0.0) != trim_cache.key(PAPER, 0.0)
    _stored_trim(heavier)
    _stored_trim(PAPER, 0.25)
    assert solves == [PAPER, heavier, PAPER]
    assert len(list(cache.glob("trim-*.json"))) == 3


def test_other_code_or_environment_is_a_miss(
    cache: Path, solves: list[ParafoilParams], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A file written under another code digest or library version is not used."""
    _stored_trim(PAPER)
    assert "\ncode " in trim_cache._environment()
    monkeypatch.setattr(trim_cache, "_environment", lambda: "dropsim trim cache, other code")
    _stored_trim(PAPER)
    assert len(solves) == 2


@pytest.mark.parametrize(
    "content",
    [
        b"",
        b'{"key": "dropsim tr',
        b"\x00\xff garbage",
        b'{"solution": ["0x1.0p+0", "0x1.0p+0", "0x1.0p+0"]}',
        b'{"key": null, "solution": 3}',
    ],
)
def test_a_corrupt_file_is_solved_again_and_rewritten(
    cache: Path, solves: list[ParafoilParams], content: bytes
) -> None:
    solved = _stored_trim(PAPER)
    (path,) = cache.glob("trim-*.json")
    path.write_bytes(content)
    assert _bits(_stored_trim(PAPER)) == _bits(solved)
    assert len(solves) == 2
    assert json.loads(path.read_text())["key"] == trim_cache.key(PAPER, 0.0)


def test_a_foreign_or_non_finite_entry_is_a_miss(cache: Path, solves: list[ParafoilParams]) -> None:
    """A file whose key is not the one asked for (a digest collision, or a hand edit), or
    whose solution is not finite, is solved again."""
    _stored_trim(PAPER)
    (path,) = cache.glob("trim-*.json")
    entry = json.loads(path.read_text())
    path.write_text(json.dumps({**entry, "key": entry["key"] + " "}))
    _stored_trim(PAPER)
    assert len(solves) == 2
    path.write_text(json.dumps({**entry, "solution": ["nan", "0x1p+0", "0x1p+0"]}))
    _stored_trim(PAPER)
    assert len(solves) == 3


def test_the_file_is_written_atomically(
    cache: Path, solves: list[ParafoilParams], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Through dropsim._atomic.atomic_write: a write that fails half-way leaves no file and
    no temporary file, and costs the run nothing (the trim is returned)."""
    from dropsim import _atomic

    def failing(path: Path, write: object) -> None:
        def half(f: object) -> None:
            f.write(b'{"key": ')  # type: ignore[attr-defined]
            raise OSError(28, "No space left on device")

        _atomic.atomic_write(path, half)

    monkeypatch.setattr(trim_cache, "atomic_write", failing)
    solved = _stored_trim(PAPER)
    assert list(cache.iterdir()) == []
    monkeypatch.undo()  # the real writer again (and the fixtures' settings gone)
    monkeypatch.setenv("DROPSIM_CACHE_DIR", str(cache.parent))
    assert _bits(_stored_trim(PAPER)) == _bits(solved)
    assert [p.name.startswith("trim-") for p in cache.iterdir()] == [True]


def test_an_unwritable_folder_only_costs_the_solve(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, solves: list[ParafoilParams]
) -> None:
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("")
    monkeypatch.setenv("DROPSIM_CACHE_DIR", str(blocker))
    assert _stored_trim(PAPER).Vh_mps > 0
    assert len(solves) == 1


def test_turned_off_nothing_is_written(cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DROPSIM_NO_TRIM_CACHE", "1")
    _stored_trim(PAPER)
    assert trim_cache.cache_dir() is None
    assert not cache.exists()


def test_a_warm_process_does_not_import_scipy_optimize(tmp_path: Path) -> None:
    """What the cache is for: a process whose vehicle is cached builds the paper's scenario
    (its trims and the prior's glide) without importing scipy.optimize."""
    script = (
        "import sys\n"
        "from dropsim.io.scenario_reader import load_scenario\n"
        f"load_scenario({str(ROOT / 'scenarios' / 'slegers2011_montecarlo.yaml')!r})\n"
        "print('scipy.optimize' in sys.modules)\n"
    )
    env = {**os.environ, "DROPSIM_CACHE_DIR": str(tmp_path)}
    env.pop("DROPSIM_NO_TRIM_CACHE", None)

    def imports_scipy_optimize() -> str:
        done = subprocess.run(
            [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
        )
        return done.stdout.strip()

    assert imports_scipy_optimize() == "True"  # cold: solved (and stored)
    assert imports_scipy_optimize() == "False"  # warm
