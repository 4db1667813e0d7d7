"""The public Python API (``dropsim.__all__``), used as a notebook user would use it.

What must hold (issue 9, item 4): the API is importable from ``dropsim`` and listed in
``__all__``; ``import dropsim`` imports none of pandas, matplotlib, numba, scipy (checked in a
fresh interpreter); every public function has a numpydoc docstring with its units and an
example, and the examples run; the examples of the README and the user guide run.
"""

from __future__ import annotations

import dataclasses
import doctest
import inspect
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import dropsim

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "guide" / "python-api.md"
API_PAGE = ROOT / "docs" / "reference" / "api.md"
HEAVY = ("numpy", "pandas", "pyarrow", "matplotlib", "numba", "scipy", "joblib", "yaml", "typer")
#: A unit in square brackets, as the docstrings write them: [m], [s], [rad], [m/s], [-], ...
UNIT = re.compile(r"\[(m|s|rad|m/s|rad/s|1/s|deg|-|m, rad)\]")
#: Name endings that say the unit (the house style: ``miss_m``, ``time_s``).
UNIT_SUFFIXES = ("_m", "_s", "_rad", "_mps", "_radps", "_per_s")


def _imported_after(code: str) -> list[str]:
    """Top-level packages of HEAVY imported by running ``code`` in a fresh interpreter."""
    probe = (
        f"import sys\n{code}\nimport json\n"
        "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, cwd=ROOT
    ).stdout
    return [m for m in json.loads(out.splitlines()[-1]) if m in HEAVY]


def test_import_dropsim_is_light() -> None:
    """``import dropsim`` and looking up the public names import no numerical library."""
    assert _imported_after("import dropsim") == []
    assert _imported_after("import dropsim; dropsim.fly; dropsim.read_impacts") == []


def test_reading_a_table_does_not_load_the_simulator_or_matplotlib() -> None:
    """read_impacts and dispersion_stats need pandas and pyarrow, not numba or matplotlib
    (a notebook that only analyses results starts fast)."""
    loaded = _imported_after(
        "import dropsim; dropsim.dispersion_stats('results/slegers2011_montecarlo')"
    )
    assert "pandas" in loaded and "numba" not in loaded and "matplotlib" not in loaded


def test_summary_frame_holds_the_statistics() -> None:
    """summary_frame: one row whose values are the statistics' own (no rounding, no
    conversion), each ellipse flattened into its axes and orientation; another type is a
    one-line error naming the argument."""
    stats = dropsim.dispersion_stats("results/slegers2011_montecarlo")
    row = dropsim.summary_frame(stats).iloc[0]
    for name in ("n_drops", "n_landed", "cep_m", "cep_ci_low_m", "cep_ci_high_m", "r90_m",
                 "r95_mpi_m", "mpi_x_m", "std_y_m", "n_bootstrap", "ci_level"):  # fmt: skip
        assert row[name] == getattr(stats, name), name
    assert row["n_failed"] == stats.n_failed == 0
    for p in (0.5, 0.95):
        e, key = stats.ellipse(p), f"ellipse_{100 * p:g}"
        assert row[f"{key}_semi_major_m"] == e.semi_major_m
        assert row[f"{key}_semi_minor_m"] == e.semi_minor_m
        assert row[f"{key}_orientation_rad"] == e.orientation_rad
    with pytest.raises(ValueError, match=r"^result: expected DispersionStats, ErrorBudget or"):
        dropsim.summary_frame(stats.ellipses[0])  # type: ignore[arg-type]


def test_every_public_name_resolves_and_unknown_names_fail() -> None:
    for name in dropsim.__all__:
        assert getattr(dropsim, name) is not None, name
        assert name in dir(dropsim)
    with pytest.raises(AttributeError, match="no attribute 'simulate_drop'"):
        _ = dropsim.simulate_drop  # type: ignore[attr-defined]
    assert len(set(dropsim.__all__)) == len(dropsim.__all__)
    assert set(dropsim.__all__) == {"__version__", *dropsim._PUBLIC}


def _public(kind: str) -> list[tuple[str, object]]:
    out = []
    for name in dropsim.__all__:
        obj = getattr(dropsim, name)
        if kind == "function" and inspect.isfunction(obj):
            out.append((name, obj))
        if kind == "class" and inspect.isclass(obj):
            out.append((name, obj))
    return out


@pytest.mark.parametrize(("name", "func"), _public("function"), ids=lambda v: str(v)[:30])
def test_public_function_docstring_states_units(name: str, func: object) -> None:
    """numpydoc sections (Parameters for each parameter, Returns, Examples), and units in
    square brackets."""
    doc = inspect.getdoc(func) or ""
    params = [p for p in inspect.signature(func).parameters]  # type: ignore[arg-type]
    if params:
        assert "Parameters\n----------" in doc, name
        for p in params:
            assert re.search(rf"^{p}\b.*:", doc, re.M), f"{name}: parameter {p} undocumented"
    assert "Returns\n-------" in doc, name
    assert "Examples\n--------" in doc and ">>> " in doc, name
    assert UNIT.search(doc), f"{name}: no unit in its docstring"


@pytest.mark.parametrize(("name", "cls"), _public("class"), ids=lambda v: str(v)[:30])
def test_public_class_docstring_documents_every_field(name: str, cls: type) -> None:
    """Every public class has a docstring; a dataclass documents each of its fields, and a
    numeric field carries its unit in its name or in its description."""
    doc = inspect.getdoc(cls) or ""
    assert doc.strip(), name
    if not dataclasses.is_dataclass(cls):
        return
    assert "Attributes\n----------" in doc, name
    for f in dataclasses.fields(cls):
        entry = re.search(rf"^([\w, ]*\b{f.name}\b[\w, ]*) : .*$\n?((?: {{4}}.*\n?)*)", doc, re.M)
        assert entry, f"{name}.{f.name} undocumented"
        if str(f.type) in ("float", "float | None") and not f.name.endswith(UNIT_SUFFIXES):
            assert UNIT.search(entry.group(2)), f"{name}.{f.name}: no unit"


def test_api_is_marked_provisional_and_the_rest_internal() -> None:
    doc = dropsim.__doc__ or ""
    assert "provisional" in doc and "internal" in doc
    page = API_PAGE.read_text(encoding="utf-8")
    assert "provisional" in page and "internal" in page
    for name in dropsim.__all__:
        if name != "__version__":
            assert f"dropsim.{name}" in page or name in page, f"{name} not on the API page"


@pytest.mark.slow
def test_docstring_examples_run(monkeypatch: pytest.MonkeyPatch) -> None:
    """The Examples of every public function (and of the package and the trajectory) run
    and print what they say, from the repository root."""
    import dropsim._api
    import dropsim.trajectory

    monkeypatch.chdir(ROOT)
    for module in (dropsim, dropsim._api, dropsim.trajectory):
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS, raise_on_error=False)
        assert result.attempted > 0 and result.failed == 0, module.__name__


def _python_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), re.S)


def _run_blocks(blocks: list[str], workdir: Path) -> dict[str, object]:
    """Run the code blocks in order in one namespace, as cells of one notebook, in a
    directory that holds the repository's scenarios and committed results."""
    (workdir / "scenarios").symlink_to(ROOT / "scenarios")
    (workdir / "results").mkdir()
    (workdir / "results" / "slegers2011_montecarlo").symlink_to(
        ROOT / "results" / "slegers2011_montecarlo"
    )
    namespace: dict[str, object] = {"__name__": "__notebook__"}
    cwd = Path.cwd()
    os.chdir(workdir)
    try:
        for block in blocks:
            exec(compile(block, str(workdir / "cell.py"), "exec"), namespace)
    finally:
        os.chdir(cwd)
    return namespace


def test_readme_python_example_runs(tmp_path: Path) -> None:
    blocks = [b for b in _python_blocks(ROOT / "README.md") if "import dropsim" in b]
    assert blocks, "README.md: expected a ```python example of the public API"
    ns = _run_blocks(blocks, tmp_path)
    assert 12.0 < float(ns["stats"].cep_m) < 22.0  # type: ignore[attr-defined]


@pytest.mark.slow
def test_user_guide_example_runs(tmp_path: Path) -> None:
    """docs/guide/python-api.md, every ```python block in order, as one notebook."""
    blocks = _python_blocks(GUIDE)
    assert len(blocks) >= 3 and "import dropsim" in blocks[0]
    ns = _run_blocks(blocks, tmp_path)
    # what the guide claims of its own small campaign and of the committed one
    summary = ns["summary"]
    assert summary.n_drops == 20 and summary.n_failed == 0  # type: ignore[attr-defined]
    assert (tmp_path / "runs" / "first" / "impacts.parquet").is_file()
    assert (tmp_path / "runs" / "first" / "cep.png").stat().st_size > 10_000
    assert 12.0 < float(ns["paper"].cep_m) < 22.0  # type: ignore[attr-defined]
