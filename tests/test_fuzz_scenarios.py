"""Property-based fuzzing of scenario loading (hypothesis).

Each example takes a shipped scenario and mutates it: a value replaced by one of another
type or an absurd size, a key removed, added or misspelt, a section restructured, a YAML
feature spliced in (aliases and alias bombs, merge keys, tags, deep nesting) or the raw text
damaged. The property: loading either returns a scenario or raises the project's own
:class:`~dropsim.io.fields.ScenarioError` with a one-line message of bounded length,
within a CPU-time and a memory budget. Nothing else may escape (no traceback of any other
type, no hang, no unbounded allocation).

Profiles (docs/reference/exit-codes.md#input-limits lists the limits exercised):

* ``ci`` (default): 200 examples, derandomised (the same examples on every run), no example
  database; well under a minute.
* ``long``: 20,000 random examples with hypothesis's example database, for local runs:
  ``DROPSIM_FUZZ=long python -m pytest tests/test_fuzz_scenarios.py``.
"""

from __future__ import annotations

import os
import tempfile
import time
import tracemalloc
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from dropsim.io.fields import ScenarioError
from dropsim.io.scenario_reader import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
TEXTS = {p.name: p.read_text(encoding="utf-8") for p in SCENARIOS}
DOCS = {name: yaml.safe_load(text) for name, text in TEXTS.items()}

#: CPU time one load may take [s]: a valid scenario loads in about 0.05 s (trim solve
#: included); 2 s leaves room for a loaded machine and catches any super-linear blow-up.
CPU_BUDGET_S = 2.0
#: Python memory one load may allocate at its peak [bytes]: an input file is at most 256 KiB.
MEMORY_BUDGET_B = 64 * 2**20
#: Longest error message accepted [characters].
MAX_MESSAGE = 1500

settings.register_profile(
    "ci",
    max_examples=200,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile(
    "long",
    max_examples=20_000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
PROFILE = os.environ.get("DROPSIM_FUZZ", "ci")

SENTINEL = "__dropsim_fuzz__"

ABSURD = [
    10**400,
    -(10**30),
    2**63,
    2**64,
    1e308,
    -1e308,
    1e-320,
    5e-324,
    float("inf"),
    float("-inf"),
    float("nan"),
    0,
    -0.0,
    "x" * 5000,
    "",
]
WORDS = [
    "normal",
    "uniform",
    "fixed",
    "table1",
    "none",
    "ramp",
    "profile",
    "dryden",
    "light",
    "surface_wind",
    "calm",
    "true_wind",
    "release",
    "tip",
    "plant",
    "slegers2011",
    "foil.yaml",
    "../../etc/passwd",
]
values = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**6), max_value=10**6),
    st.floats(),
    st.sampled_from(ABSURD),
    st.sampled_from(WORDS),
    st.text(max_size=20),
    st.lists(st.integers(min_value=-5, max_value=5), max_size=3),
    st.dictionaries(st.sampled_from(["a", "mean", "std", "model"]), st.integers(), max_size=3),
)

# YAML features spliced in where the sentinel stands (the text of a value).
FEATURES = [
    '!!python/object/apply:os.system ["true"]',
    "!!python/name:os.system",
    "!!binary aGVsbG8=",
    "!!set {a, b}",
    "!!timestamp 2001-02-30",
    "2001-12-14",
    "!!float abc",
    "!!int 0x" + "f" * 5000,
    "9" * 5000,
    "!custom 1",
    "!!omap [a: 1, b: 2]",
    "{<<: *m}",
    "{<<: [*m, *m], extra: 1}",
    "{<<: 5}",
    "*m",
    "*undefined",
    "*bomb",
    "&self [*self]",
    "0o777",
    "1_000.5",
    ".inf",
    "-.nan",
    "~",
    "'quoted: [not, a, list]'",
]
ANCHORS = "x_anchor: &m {distribution: normal, mean: 0.0, std: 1.0}\n"
#: The 600-byte alias bomb of the adversarial pass (9**9 leaves), only where ``*bomb`` is used.
BOMB = (
    'x_b0: &b0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]\n'
    + "".join(f"x_b{i}: &b{i} [{', '.join([f'*b{i - 1}'] * 9)}]\n" for i in range(1, 8))
    + "x_bomb: &bomb [*b7, *b7, *b7, *b7, *b7, *b7, *b7, *b7, *b7]\n"
)


def _with_anchors(text: str, feature: str) -> str:
    """The dumped document with the anchors after its first line and ``feature`` in place
    of the sentinel."""
    head, _, tail = text.partition("schema_version: 1\n")
    anchors = ANCHORS + (BOMB if "*bomb" in feature else "")
    return head + "schema_version: 1\n" + anchors + tail.replace(SENTINEL, feature, 1)


NOISE = [*":{}[]&*!|>-?,#%@`'\"\t\n ", "\x00", "\ufeff", "\x85", "\u2028", "é"]


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _parent(doc: Any, path: tuple[Any, ...]) -> Any:
    node = doc
    for part in path[:-1]:
        node = node[part]
    return node


def _mutate_structure(data: st.DataObject, doc: Any) -> Any:
    """One or more structural mutations of the parsed document (in place)."""
    for _ in range(data.draw(st.integers(min_value=1, max_value=3), label="n_mutations")):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            return data.draw(values, label="whole document")
        path = data.draw(st.sampled_from(paths), label="path")
        parent = _parent(doc, path)
        op = data.draw(st.sampled_from(["set", "delete", "add", "rename", "listify"]))
        key = path[-1]
        if op == "set":
            parent[key] = data.draw(values, label="value")
        elif op == "delete":
            del parent[key]
        elif op == "add" and isinstance(parent, dict):
            new = data.draw(st.one_of(st.text(max_size=12), st.integers()), label="new key")
            parent[new] = data.draw(values, label="new value")
        elif op == "rename" and isinstance(parent, dict) and isinstance(key, str) and key:
            i = data.draw(st.integers(min_value=0, max_value=len(key) - 1), label="typo at")
            parent[key[:i] + key[i + 1 :] + "x"] = parent.pop(key)
        elif op == "listify":
            value = parent[key]
            parent[key] = list(value.values()) if isinstance(value, dict) else [value]
    return doc


def _splice_feature(data: st.DataObject, doc: Any) -> str:
    """A YAML feature where one value was: aliases, merges, tags, nesting."""
    paths = [p for p in _paths(doc) if p]
    path = data.draw(st.sampled_from(paths), label="feature path")
    _parent(doc, path)[path[-1]] = SENTINEL
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=False, width=1000)
    kind = data.draw(st.sampled_from(["feature", "nesting"]), label="feature kind")
    if kind == "nesting":
        depth = data.draw(st.integers(min_value=1, max_value=3000), label="depth")
        feature = "[" * depth + "]" * depth
    else:
        feature = data.draw(st.sampled_from(FEATURES), label="feature")
    return _with_anchors(text, feature)


def _damage_text(data: st.DataObject, text: str) -> str:
    """Raw text damage: cut a slice, insert noise, or truncate."""
    for _ in range(data.draw(st.integers(min_value=1, max_value=4), label="n_damages")):
        n = len(text)
        i = data.draw(st.integers(min_value=0, max_value=n), label="at")
        op = data.draw(st.sampled_from(["cut", "insert", "truncate"]), label="damage")
        if op == "cut":
            j = data.draw(st.integers(min_value=i, max_value=min(n, i + 40)), label="to")
            text = text[:i] + text[j:]
        elif op == "insert":
            noise = data.draw(st.lists(st.sampled_from(NOISE), min_size=1, max_size=5))
            text = text[:i] + "".join(noise) + text[i:]
        else:
            text = text[:i]
    return text


def _load_within_budget(text: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzzed.yaml"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        tracemalloc.start()
        t0 = time.process_time()
        try:
            load_scenario(path)
            event("loaded")
        except ScenarioError as exc:
            message = str(exc)
            event("refused: " + ("YAML" if "invalid YAML" in message else "a key or value"))
            assert "\n" not in message and "\r" not in message, message[:500]
            assert len(message) <= MAX_MESSAGE, message[:500]
            assert message.startswith(f"{path}"), message[:500]
        finally:
            cpu = time.process_time() - t0
            _, peak = tracemalloc.get_traced_memory()
            tracemalloc.stop()
        assert cpu < CPU_BUDGET_S, f"{cpu:.2f} s CPU"
        assert peak < MEMORY_BUDGET_B, f"{peak / 2**20:.1f} MiB"


@settings(settings.get_profile(PROFILE))
@given(data=st.data())
def test_mutated_scenarios_load_or_raise_one_line_scenario_errors(data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(sorted(TEXTS)), label="scenario")
    kind = data.draw(st.sampled_from(["structure", "feature", "text"]), label="mutation")
    if kind == "structure":
        doc = _mutate_structure(data, yaml.safe_load(TEXTS[name]))
        text = yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)
    elif kind == "feature":
        text = _splice_feature(data, yaml.safe_load(TEXTS[name]))
    else:
        text = _damage_text(data, TEXTS[name])
    _load_within_budget(text)


def test_the_fuzzer_reaches_the_limits() -> None:
    """The spliced features reach the bounded loader's refusals (so the property above is
    exercised against them), and the anchors spliced in with them are harmless themselves."""
    merged = _with_anchors(
        yaml.safe_dump({**DOCS["slegers2011_montecarlo.yaml"], "name": SENTINEL}), "'x'"
    )
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "x.yaml"
        path.write_text(merged)
        try:
            load_scenario(path)
        except ScenarioError as exc:
            assert "x_anchor: unknown key" in str(exc), str(exc)  # parsed, then refused
    doc = DOCS["slegers2011_montecarlo.yaml"]
    assert "parafoil" in doc
    for feature, word in (("*bomb", "aliases expand"), ("[" * 40 + "]" * 40, "nested deeper")):
        text = _with_anchors(
            yaml.safe_dump({**doc, "parafoil": SENTINEL}, sort_keys=False), feature
        )
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "x.yaml"
            path.write_text(text)
            try:
                load_scenario(path)
            except ScenarioError as exc:
                assert word in str(exc), str(exc)
            else:
                raise AssertionError(f"{feature[:10]!r} was accepted")
