"""The campaign's own writing and reading without pandas (dropsim.io.impacts_table): the
arrays built from buffers are pa.array's, the columns read as numpy are pandas' to_numpy(),
and a one-drop campaign imports none of pandas, joblib, pyarrow.compute and scipy.optimize."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from _support import ROOT

from dropsim.io.impacts_table import (
    _array_from_buffers,
    read_column_arrays,
    read_parquet,
    rows_to_table,
)

SCENARIO = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"
_FLOATS = [1.5, -0.0, 0.0, math.inf, -math.inf, math.nan, 5e-324, 1.7976931348623157e308, None]
_INTS = [0, 1, -1, 2**63 - 1, -(2**63), None, 12345678901234]
_STRINGS = ["landed", "", None, "é ✓ 漢字", "error: x\ny", "a" * 1000]


@pytest.mark.parametrize(
    ("values", "arrow_type"),
    [
        (_FLOATS, pa.float64()),
        ([0.25, 3.0], pa.float64()),
        ([None, None], pa.float64()),
        ([], pa.float64()),
        (_INTS, pa.int64()),
        ([7, 8, 9], pa.int64()),
        (_STRINGS, pa.string()),
        (["only"], pa.string()),
        ([None], pa.string()),
    ],
)
def test_buffer_built_arrays_are_pa_arrays(values: list[object], arrow_type: pa.DataType) -> None:
    built = _array_from_buffers(values, arrow_type)
    assert built is not None
    built.validate(full=True)
    expected = pa.array(values, type=arrow_type)
    assert built.type == expected.type
    assert built.is_null().to_pylist() == expected.is_null().to_pylist()
    if arrow_type != pa.float64():
        assert built.equals(expected)
    else:  # every bit, NaN's and -0.0's included (Arrow's equals says NaN != NaN)
        got = np.frombuffer(built.buffers()[1], dtype=np.uint64)
        want = np.frombuffer(expected.buffers()[1], dtype=np.uint64)
        valid = np.array([v is not None for v in values], dtype=bool)
        assert np.array_equal(got[valid], want[valid])


@pytest.mark.parametrize(
    ("values", "arrow_type"),
    [
        ([1.0, 2], pa.float64()),  # an int in a float column: pa.array decides
        ([1.0, True], pa.float64()),
        ([np.float64(1.0)], pa.float64()),
        ([1, 2.0], pa.int64()),
        ([True], pa.int64()),
        ([2**63], pa.int64()),
        (["a", 1], pa.string()),
        (["\ud800"], pa.string()),  # a lone surrogate
        ([1.0], pa.float32()),
        ([True], pa.bool_()),
    ],
)
def test_anything_else_is_left_to_pa_array(values: list[object], arrow_type: pa.DataType) -> None:
    assert _array_from_buffers(values, arrow_type) is None


def test_rows_to_table_keeps_its_errors() -> None:
    schema = pa.schema([("drop_id", pa.int64()), ("miss_m", pa.float64())])
    with pytest.raises(ValueError, match="column 'miss_m': expected double values"):
        rows_to_table([{"drop_id": 0, "miss_m": "far"}], schema)
    table = rows_to_table([{"drop_id": 0, "miss_m": 1.25}, {"drop_id": 1}], schema)
    assert table.equals(pa.table({"drop_id": [0, 1], "miss_m": [1.25, None]}, schema=schema))


def test_columns_read_as_numpy_are_pandas_to_numpy(tmp_path: Path) -> None:
    path = tmp_path / "t.parquet"
    x = pa.chunked_array([pa.array([1.0, None, -0.0]), pa.array([None, math.nan, 2.5])])
    s = pa.chunked_array([pa.array(["a", None, "b"]), pa.array(["", "é", None])])
    n = pa.chunked_array([pa.array([1, 2, 3]), pa.array([4, None, 6])])
    pq.write_table(pa.table({"x": x, "s": s, "n": n}), path, row_group_size=2)
    got = read_column_arrays(path, ["x", "s", "n", "absent"])
    assert list(got) == ["x", "s", "n"]
    frame = pq.read_table(path).to_pandas()
    for name, values in got.items():
        want = frame[name].to_numpy()
        assert values.dtype == want.dtype, name
        assert [repr(v) for v in values] == [repr(v) for v in want], name
    committed = ROOT / "results" / "slegers2011_montecarlo" / "impacts.parquet"
    assert read_parquet(committed).equals(pq.read_table(committed))


def test_a_one_drop_campaign_imports_no_pandas(tmp_path: Path) -> None:
    """What the above is for: the command's whole process, start to summary."""
    script = (
        "import sys\n"
        "from dropsim.cli import main\n"
        f"sys.argv = ['dropsim', 'run', {str(SCENARIO)!r}, '--drops', '1',"
        f" '--out', {str(tmp_path / 'out')!r}, '-q']\n"
        "try:\n    main()\nexcept SystemExit as exc:\n    assert not exc.code, exc.code\n"
        "heavy = ('pandas', 'pyarrow.dataset', 'pyarrow.compute', 'scipy.optimize', 'joblib')\n"
        "print(sorted(m for m in heavy if m in sys.modules))\n"
    )
    env = {**os.environ, "DROPSIM_CACHE_DIR": str(tmp_path / "cache")}
    for _ in range(2):  # the first run may solve the trim (scipy.optimize); the second not
        done = subprocess.run(
            [sys.executable, "-c", script], env=env, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr[-2000:]
        if (tmp_path / "out").exists():
            import shutil

            shutil.rmtree(tmp_path / "out")
    assert done.stdout.strip().splitlines()[-1] == "[]"
