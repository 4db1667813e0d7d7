"""Bounded memory and time for any input, and one-line errors with the documented exit codes.

One test (or one parametrised family) per defect family of the adversarial pass, each with
the pass's own example as a case: YAML alias bombs and deep nesting (under a memory limit, in
a subprocess), absurd numbers and resolution parameters, the drop-count bound, regular files
only, the parser's errors, ``trim`` without a trim glide, ``cep`` on crafted tables, internal
errors, and the clearer messages (parafoil file, size limit, numerical warnings, merge keys).
The limits are documented in docs/reference/exit-codes.md.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tracemalloc
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml
from _support import ROOT
from typer.testing import CliRunner

from dropsim.cli import _common, app
from dropsim.io import safe_yaml
from dropsim.io.campaign_folder import CampaignIdentity
from dropsim.io.fields import ScenarioError
from dropsim.io.impacts_schema import impacts_schema
from dropsim.io.parts import PartStore
from dropsim.io.scenario_reader import load_scenario
from dropsim.scenario import MAX_DROPS, MAX_ROOT_SEED

MONTE_CARLO = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"
FIG7 = ROOT / "scenarios" / "slegers2011_fig7.yaml"
TABLE = ROOT / "results" / "slegers2011_montecarlo" / "impacts.parquet"
runner = CliRunner()


def _base() -> dict[str, Any]:
    data = yaml.safe_load(MONTE_CARLO.read_text())
    assert isinstance(data, dict)
    return data


def _write(tmp_path: Path, data: dict[str, Any], name: str = "case.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _one_error_line(output: str) -> str:
    lines = [line for line in output.splitlines() if line.strip()]
    assert len(lines) == 1, output[:2000]
    assert lines[0].startswith("dropsim: error: "), lines[0]
    assert "Traceback" not in output
    return lines[0]


def _alias_bomb(levels: int = 9) -> str:
    """The pass's 600-byte bomb: nine levels of nine aliases, 9**9 = 387 million leaves."""
    lines = ['a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    for i in range(1, levels):
        refs = ", ".join([f"*a{i - 1}"] * 9)
        lines.append(f"a{i}: &a{i} [{refs}]")
    return "\n".join(lines)


# -- YAML: alias bombs and nesting, under a memory limit ----------------------------------------

_LIMITED = r"""
import json, resource, sys
limit = 1 << 30  # 1 GiB of address space: the bombs grew to 9.5 GiB before
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
from typer.testing import CliRunner
from dropsim.cli import app
out = []
for args in json.loads(sys.argv[1]):
    res = CliRunner().invoke(app, args)
    out.append([res.exit_code, res.output])
print(json.dumps(out))
"""


@pytest.mark.slow
def test_alias_bombs_nesting_and_special_files_are_one_line_under_a_memory_limit(
    tmp_path: Path,
) -> None:
    """A 600-byte alias bomb in ``parafoil.variant`` or a distribution name, 5,000 nested
    brackets (validate, run and fly), a FIFO and /dev/zero: each a one-line error, exit 2,
    within 1 GiB of address space and a time limit (the FIFO hung, /dev/zero raised
    MemoryError, the bomb grew to 9.5 GiB in 110 s, the nesting gave a 3,000-line trace)."""
    base = MONTE_CARLO.read_text()
    bomb_head = "schema_version: 1\nx_bomb:\n" + "".join(
        f"  {line}\n" for line in _alias_bomb().splitlines()
    )
    in_variant = tmp_path / "bomb_variant.yaml"
    in_variant.write_text(
        base.replace("schema_version: 1", bomb_head, 1).replace(
            "parafoil: slegers2011", "parafoil: {variant: *a8}"
        )
    )
    assert len(_alias_bomb()) < 700
    in_distribution = tmp_path / "bomb_distribution.yaml"
    in_distribution.write_text(
        base.replace("schema_version: 1", bomb_head, 1).replace(
            "north_offset_m: {distribution: normal,", "north_offset_m: {distribution: *a8,"
        )
    )
    nested = tmp_path / "nested.yaml"
    nested.write_text(base.replace("parafoil: slegers2011", "parafoil: " + "[" * 5000 + "]" * 5000))
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    out = str(tmp_path / "out")
    cases = [
        ["validate", str(in_variant)],
        ["validate", str(in_distribution)],
        ["run", str(in_variant), "--out", out],
        ["validate", str(nested)],
        ["run", str(nested), "--out", out],
        ["fly", str(nested), "--out", out],
        ["validate", str(fifo)],
        ["validate", "/dev/zero"],
    ]
    proc = subprocess.run(
        [sys.executable, "-c", _LIMITED, json.dumps(cases)],
        capture_output=True,
        text=True,
        timeout=300,  # a loaded CI machine; each case takes well under a second of CPU
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = json.loads(proc.stdout.strip().splitlines()[-1])
    expected = [
        "aliases expand to more than",
        "aliases expand to more than",
        "aliases expand to more than",
        "nested deeper than 32 levels",
        "nested deeper than 32 levels",
        "nested deeper than 32 levels",
        "is a FIFO, not a regular file",
        "not a regular file",
    ]
    for args, (code, output), word in zip(cases, results, expected, strict=True):
        assert code == 2, (args, output[:2000])
        line = _one_error_line(output)
        assert word in line, (args, line)
        assert len(line) < 300, line


def test_loader_bounds_alias_expansion_and_depth() -> None:
    """The bounded loader itself: a small anchor reused is fine, the bomb is refused at
    composition (before anything is built); a recursive alias, 33 levels and 20,001 values
    are refused."""
    ok = "d: &d {distribution: normal, mean: 0.0, std: 1.0}\na: *d\nb: *d\n"
    assert safe_yaml.parse_yaml(ok)["b"] == {"distribution": "normal", "mean": 0.0, "std": 1.0}
    with pytest.raises(safe_yaml.YamlFileError, match="aliases expand to more than 10000"):
        safe_yaml.parse_yaml(_alias_bomb())
    with pytest.raises(safe_yaml.YamlFileError, match="alias used inside its own anchor"):
        safe_yaml.parse_yaml("a: &a [1, *a]\n")
    assert safe_yaml.parse_yaml("[" * 32 + "]" * 32) is not None
    with pytest.raises(safe_yaml.YamlFileError, match="nested deeper than 32"):
        safe_yaml.parse_yaml("[" * 33 + "]" * 33)
    with pytest.raises(safe_yaml.YamlFileError, match="nested deeper than 32"):
        safe_yaml.parse_yaml("a:\n" + "".join("  " * i + f"k{i}:\n" for i in range(1, 40)))
    with pytest.raises(safe_yaml.YamlFileError, match="more than 20000 values"):
        safe_yaml.parse_yaml("[" + "1, " * 20_000 + "]")


def test_echoed_values_are_cut(tmp_path: Path) -> None:
    """Error messages never repr raw values of any size: a 100 kB distribution name, a
    key of 100 kB, an alias-shared list within the budget and a 400-digit integer."""
    huge = "x" * 100_000
    data = _base()
    data["dispersions"]["release"]["north_offset_m"]["distribution"] = huge
    cases = [_write(tmp_path, data, "name.yaml")]
    data = _base()
    data["wind"][huge] = 1.0
    cases.append(_write(tmp_path, data, "key.yaml"))
    shared = tmp_path / "shared.yaml"
    shared.write_text(
        MONTE_CARLO.read_text()
        .replace("schema_version: 1", "schema_version: 1\nx_list: &l [" + "1, " * 900 + "1]", 1)
        .replace("parafoil: slegers2011", "parafoil: {variant: [*l, *l, *l, *l, *l, *l, *l]}")
    )
    cases.append(shared)
    digits = tmp_path / "digits.yaml"
    digits.write_text(MONTE_CARLO.read_text().replace("drops: 100", "drops: " + "9" * 400))
    cases.append(digits)
    for path in cases:
        with pytest.raises(ScenarioError) as info:
            load_scenario(path)
        message = str(info.value)
        assert "\n" not in message and len(message) < len(str(path)) + 400, message[:500]


# -- numbers and resolution parameters ----------------------------------------------------------


@pytest.mark.parametrize(
    ("case", "section", "key", "value", "word"),
    [
        # the pass's absurd numbers: OverflowError tracebacks before
        ("400-digit altitude", "release", "altitude_m", int("9" * 400), "magnitude <= 1e+09"),
        ("control period 1e308", "simulation", "control_period_s", 1e308, "magnitude <= 1e+09"),
        ("dt 1e-320", "simulation", "dt_s", 1e-320, "magnitude >= 1e-12"),
        ("400-digit seed", "campaign", "seed", int("9" * 400), "2**63 - 1"),
        # the pass's resolution parameters: 13 s a drop, 5.2 GiB arrays before
        ("dt 1e-6", "simulation", "dt_s", 1e-6, "0.001 <= dt"),
        ("control period 1e6", "simulation", "control_period_s", 1.0e6, "to 10 s"),
        ("max time 1e8", "simulation", "max_time_s", 1.0e8, "<= 86400 s"),
        ("IDVD nodes 10^6", "guidance.idvd", "n_nodes", 10**6, "3-1000"),
        ("IDVD iterations", "guidance.idvd", "max_iterations", 10**9, "1-10000"),
        ("MPC horizon", "control", "horizon_steps", 10**6, "1-200"),
        ("release 10^8 m", "release", "altitude_m", 1.0e8, "<= 30000 m"),
    ],
)
def test_absurd_numbers_and_resolutions_are_range_checked(
    tmp_path: Path, case: str, section: str, key: str, value: Any, word: str
) -> None:
    data = _base()
    node = data
    for part in section.split("."):
        node = node[part]
    node[key] = value
    path = _write(tmp_path, data)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert f": {section}.{key}: " in message and word in message, message
    assert len(message) < 400


@pytest.mark.parametrize(
    ("step", "word"),
    [(1e-4, "0.1 <= step <= 10 m"), (1e-6, "0.1 <= step <= 10 m"), (1e-320, "magnitude")],
)
def test_gust_step_has_a_lower_bound(tmp_path: Path, step: float, word: str) -> None:
    """``wind.gusts.altitude_step_m: 1e-4`` cost 13 s a drop and ``1e-6`` tried to allocate
    5.2 GiB an array: refused at load, naming the key and the bound."""
    data = _base()
    data["wind"]["gusts"] = {"model": "dryden", "intensity": "light", "altitude_step_m": step}
    with pytest.raises(ScenarioError) as info:
        load_scenario(_write(tmp_path, data))
    assert ": wind.gusts.altitude_step_m: " in str(info.value)
    assert word in str(info.value)


def test_the_parsers_root_seed_bound_is_the_scenarios() -> None:
    """The commands check --seed against the root-seed bound of the scenario model (repeated
    in the CLI so that its checks import no numerical core)."""
    assert _common.MAX_ROOT_SEED == MAX_ROOT_SEED == 2**63 - 1


def test_drop_count_is_bounded_and_no_campaign_size_list(tmp_path: Path) -> None:
    """``--drops 1000000000000`` (and ``campaign.drops``) is refused at the documented
    maximum of 10^8, and the drops still to fly of a 10^8-drop campaign are runs of ids,
    not a list of 10^8 integers (which would take about 3.6 GB)."""
    assert _common.MAX_DROPS == MAX_DROPS == 10**8
    for command in (["run", str(MONTE_CARLO)], ["budget", str(MONTE_CARLO)]):
        res = runner.invoke(app, [*command, "--drops", "1000000000000", "--out", str(tmp_path)])
        assert res.exit_code == 2
        assert "1 to 100000000" in _one_error_line(res.output)
    res = runner.invoke(app, ["fly", str(FIG7), "--drop", str(10**8)])
    assert res.exit_code == 2 and "--drop" in _one_error_line(res.output)
    data = _base()
    data["campaign"]["drops"] = 10**12
    with pytest.raises(ScenarioError, match=r"campaign\.drops: expected an integer 1 to 100000000"):
        load_scenario(_write(tmp_path, data))

    identity = CampaignIdentity.of("text", root_seed=1, n_drops=MAX_DROPS)
    tracemalloc.start()
    try:
        store = PartStore(tmp_path / "big", identity, resume=False, schema=impacts_schema(None))
        missing = store.missing_ids()
        n_missing = len(missing)
        first = missing[:3]
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert n_missing == MAX_DROPS and first == [0, 1, 2] and missing[-1] == MAX_DROPS - 1
    assert peak < 5_000_000, peak  # bytes; a list would be about 3.6e9


# -- files --------------------------------------------------------------------------------------


def test_only_regular_files_of_bounded_size(tmp_path: Path) -> None:
    """A FIFO, a device, a directory and a file over the size limit: refused without reading
    (the FIFO is opened non-blocking, so this test cannot hang on it)."""
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    big = tmp_path / "big.yaml"
    big.write_text("schema_version: 1\n# " + "x" * safe_yaml.MAX_FILE_BYTES + "\n")
    for path, word in (
        (fifo, "is a FIFO, not a regular file"),
        (Path("/dev/zero"), "is a device or socket, not a regular file"),
        (tmp_path, "is a directory"),
        (big, "larger than the 256 KiB (262144 bytes) limit"),
    ):
        with pytest.raises(ScenarioError) as info:
            load_scenario(path)
        assert word in str(info.value) and str(path) in str(info.value)


# -- the command line ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "args",
    [
        ["run", str(MONTE_CARLO), "--drops", "abc"],
        ["run", str(MONTE_CARLO), "--jobs", "two"],
        ["budget", str(MONTE_CARLO), "--seed", "x"],
        ["fly", str(FIG7), "--drop", "1.5"],
        ["trim", "--sample-time", "fast"],
        ["validate"],
        ["validate", "--bogus", "x"],
        ["cep"],
        ["nosuchcommand"],
    ],
)
def test_parser_errors_are_one_line(args: list[str]) -> None:
    """The parser's own errors are one ``dropsim: error:`` line, exit 2 (a 5-6-line Rich box
    before)."""
    res = runner.invoke(app, args)
    assert res.exit_code == 2
    line = _one_error_line(res.output)
    assert "--help" in line


def test_unreadable_file_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "secret.yaml"
    path.write_text(MONTE_CARLO.read_text())
    path.chmod(0)
    try:
        if os.access(path, os.R_OK):
            pytest.skip("running as a user who reads any file (root)")
        res = runner.invoke(app, ["validate", str(path)])
        assert res.exit_code == 2
        assert "cannot read the file" in _one_error_line(res.output)
    finally:
        path.chmod(0o644)


def test_trim_without_a_trim_glide_is_one_line(tmp_path: Path) -> None:
    """``dropsim trim`` on a vehicle with no steady glide: one line, exit 2, as ``validate``
    (a RuntimeError traceback before). Cm0 = 30 leaves no pitch equilibrium."""
    foil = tmp_path / "foil.yaml"
    foil.write_text("schema_version: 1\nbase: slegers2011\nCm0: 30.0\n")
    res = runner.invoke(app, ["trim", "--parafoil", str(foil)])
    assert res.exit_code == 2
    assert "no steady glide" in _one_error_line(res.output)


@pytest.mark.slow  # a process of its own: pytest records warnings rather than showing them
def test_numerical_warnings_do_not_leak_raw() -> None:
    """A NumPy floating-point warning reaches the user as one ``dropsim: warning:`` line,
    not as NumPy's two-line report with its source. The shipped vehicles raise none, so the
    trim computation is made to divide by zero first (the command goes on, exit 0)."""
    code = (
        "import numpy as np\n"
        "from dropsim.truth import trim as trim_analysis\n"
        "original = trim_analysis.trim\n"
        "def trim(*args, **kwargs):\n"
        "    np.float64(1.0) / np.float64(0.0)\n"
        "    return original(*args, **kwargs)\n"
        "trim_analysis.trim = trim\n"
        "from dropsim.cli import main\n"
        "main()\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, "trim"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert lines and all(line.startswith("dropsim: ") for line in lines), proc.stderr
    assert "RuntimeWarning" not in proc.stderr
    assert any(line.startswith("dropsim: warning: numerical:") for line in lines), proc.stderr


def _crafted(tmp_path: Path, name: str, table: pa.Table) -> Path:
    path = tmp_path / name
    pq.write_table(table, path)
    return path


def test_cep_on_crafted_tables(tmp_path: Path) -> None:
    """Non-UTF-8 metadata (a traceback before), repeated drop ids and zero rows (silent
    before) are each refused in one line, exit 2."""
    table = pq.read_table(TABLE)
    meta = dict(table.schema.metadata)
    bad_meta = {**meta, b"dropsim.dropsim_version": b"\xff\xfe"}
    cases = {
        "non-UTF-8 metadata": (
            _crafted(tmp_path, "meta.parquet", table.replace_schema_metadata(bad_meta)),
            "metadata is not UTF-8",
        ),
        "repeated drop ids": (
            _crafted(
                tmp_path,
                "dup.parquet",
                pa.concat_tables([table, table.slice(0, 2)]).replace_schema_metadata(meta),
            ),
            "drop ids appear more than once (2 repeats, first 0)",
        ),
        "zero rows": (
            _crafted(tmp_path, "zero.parquet", table.slice(0, 0).replace_schema_metadata(meta)),
            "no rows (expected 100 drops)",
        ),
        "missing rows": (
            _crafted(tmp_path, "short.parquet", table.slice(0, 90).replace_schema_metadata(meta)),
            "90 rows for a campaign of 100 drops",
        ),
    }
    for case, (path, word) in cases.items():
        res = runner.invoke(app, ["cep", str(path)])
        assert res.exit_code == 2, case
        assert word in _one_error_line(res.output), case


@pytest.mark.slow  # three plots rendered
def test_cep_plot_without_extension_writes_the_file_it_prints(tmp_path: Path) -> None:
    plot = tmp_path / "dispersion"
    res = runner.invoke(app, ["cep", str(TABLE), "--plot", str(plot)])
    assert res.exit_code == 0, res.output
    assert f"plot: {plot}  histogram: {tmp_path / 'dispersion_hist.png'}" in res.output
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "dispersion_hist.png").is_file()
    assert not (tmp_path / "dispersion.png").exists()
    res = runner.invoke(app, ["cep", str(TABLE), "--plot", str(tmp_path / "x.nosuch")])
    assert res.exit_code == 2 and "unknown image format" in _one_error_line(res.output)
    res = runner.invoke(app, ["cep", str(TABLE), "--plot", str(tmp_path / "no" / "x.png")])
    assert res.exit_code == 3
    assert "cannot write the plot" in res.output.splitlines()[-1]


def test_internal_error_shows_traceback_and_asks_for_a_report(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """An unexpected exception is a bug: its traceback, one line asking for a report, exit 1."""
    import dropsim.io.scenario_reader as scenario_reader

    def broken(path: object, **kwargs: object) -> None:
        raise ZeroDivisionError("a deliberate bug")

    monkeypatch.setattr(scenario_reader, "load_scenario", broken)
    res = runner.invoke(app, ["validate", str(MONTE_CARLO)])
    assert res.exit_code == 1
    assert "Traceback" in res.output and "ZeroDivisionError: a deliberate bug" in res.output
    last = res.output.strip().splitlines()[-1]
    assert last.startswith("dropsim: internal error:") and "report" in last


def test_exit_code_table_is_documented() -> None:
    """docs/reference/exit-codes.md lists exactly the codes the commands use."""
    text = (ROOT / "docs" / "reference" / "exit-codes.md").read_text()
    rows = dict(re.findall(r"^\| `?(\d+)`? \| ([^|]+) \|", text, flags=re.MULTILINE))
    assert set(rows) == {"0", "1", "2", "3", "4", "130"}
    codes = (
        _common.EXIT_OK,
        _common.EXIT_INTERNAL,
        _common.EXIT_BAD_INPUT,
        _common.EXIT_OUTPUT_ERROR,
        _common.EXIT_NO_ANSWER,
        _common.EXIT_INTERRUPTED,
    )
    assert codes == (0, 1, 2, 3, 4, 130)
    for limit in ("10^8", "256 KiB", "20,000", "32", "10,000"):
        assert limit in text


# -- clearer messages (item 5) ------------------------------------------------------------------


def test_missing_parafoil_file_names_the_scenario_and_key(tmp_path: Path) -> None:
    data = _base()
    data["parafoil"] = "no_such_foil.yaml"
    path = _write(tmp_path, data)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: parafoil: parafoil file ")
    assert "no_such_foil.yaml: file not found" in str(info.value)
    data["parafoil"] = {"file": "no_such_foil.yaml", "mass_kg": 3.0}
    with pytest.raises(ScenarioError, match=r"case\.yaml: parafoil\.file: parafoil file"):
        load_scenario(_write(tmp_path, data))


def test_merge_keys_work(tmp_path: Path) -> None:
    """``<<: *anchor`` merges (the explicit keys win), as the YAML merge-key type says; a
    merge of something that is not a mapping is one line naming the place."""
    text = MONTE_CARLO.read_text()
    merged = text.replace(
        "    north_offset_m: {distribution: normal, mean: 0.0, std: 50.0}\n"
        "    east_offset_m: {distribution: normal, mean: 0.0, std: 50.0}\n",
        "    north_offset_m: &fifty {distribution: normal, mean: 0.0, std: 50.0}\n"
        "    east_offset_m: {<<: *fifty}\n",
    ).replace(
        "    ground_increment_mps: {distribution: normal, mean: 0.0, std: 1.5}",
        "    ground_increment_mps: {<<: *fifty, std: 1.5}",
    )
    assert merged.count("<<: *fifty") == 2
    path = tmp_path / "merged.yaml"
    path.write_text(merged)
    assert load_scenario(path) == load_scenario(MONTE_CARLO)
    path.write_text(merged.replace("{<<: *fifty}", "{<<: 5}"))
    with pytest.raises(ScenarioError, match=r"line \d+, column \d+: invalid YAML: expected a "):
        load_scenario(path)
