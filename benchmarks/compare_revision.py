"""Speed of this tree against a git revision, measured in one alternating run.

Checks the base revision (``--base``, default ``50606a9``, the starting commit of issue 29)
out into a temporary git worktree, then runs every measurement in fresh interpreters, base
and current in turn (A B A B ..., ``--rounds`` pairs), with the same Python
(``sys.executable``) and ``PYTHONPATH`` pointing at each tree. "Current" is the tree this
file is in, uncommitted changes included. The measurements, on
``scenarios/slegers2011_montecarlo.yaml`` (each tree's own copy):

cpu
    CPU per paper drop: a child loads the scenario, flies one warm-up drop (numba's cache,
    the trim, the MPC gains), then ``--batches`` batches of ``--batch-drops`` drops (drops
    1, 2, ... in order, the same ones in both trees); ``time.process_time`` per batch, the
    sampling done beforehand and excluded. One value per batch.
plan
    The plan benchmark at fixed small settings (``PlanSettings(drops_per_point=20,
    resolution_m=250)``, about 1,200 drops, about a minute on the starting commit),
    ``jobs=1`` in the child, after a warm-up drop: CPU (the process and any children) per
    drop flown, the plan's search and bookkeeping included.
startup
    Wall time of ``dropsim run <scenario> --drops 1`` (interpreter start-up, imports, the
    scenario, one drop, the table), warm: with the tree's numba cache and Python bytecode
    filled (by a warm-up run before the rounds; the children write bytecode even where
    ``PYTHONDONTWRITEBYTECODE`` is set), and cold: ``NUMBA_CACHE_DIR`` set to a new empty
    directory, which numba then uses instead of the in-tree ``__pycache__`` folders, so it
    compiles everything, and ``DROPSIM_CACHE_DIR`` too (dropsim's own caches, such as the
    trim's, where the tree has them); the bytecode stays warm.
campaign
    Only with ``--full`` or ``--drops``: wall time of ``dropsim run <scenario> --drops 10000
    --jobs 2`` (``--drops`` sets the number).

For each it prints the base's and the current tree's median and minimum, the ratio of the
medians current/base (and of the minima), and the issue's target. Then the current tree's
``benchmarks/profile_drop.py`` table (``--profile-drops`` drops; 0 skips it).

Only options the base knows are passed to it. ``--engine NAME`` is passed to the current
tree alone (``simulate_drop(..., engine=)``, ``plan_release(..., engine=)``, ``dropsim run
--engine``), and only where it accepts one; without ``--engine`` both trees use their
defaults.

The machine's load moves wall and even CPU times (contention for cores and caches); the
alternation spreads it over both trees alike, and the load average is printed at the start
and the end. Run it niced on a shared machine.

Run:  nice -n 10 python benchmarks/compare_revision.py                  (about 10 minutes)
      nice -n 10 python benchmarks/compare_revision.py --full --rounds 3  (+ 10,000-drop runs)
      python benchmarks/compare_revision.py --base main --rounds 1 --drops 200 \\
          --only cpu,campaign --batches 1 --profile-drops 20             (a quick check)
"""

from __future__ import annotations

import argparse
import hashlib
import inspect
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = Path("scenarios") / "slegers2011_montecarlo.yaml"
DEFAULT_BASE = "50606a9"

#: The plan benchmark's fixed settings (about 1,200 drops on the paper's scenario).
PLAN_DROPS_PER_POINT = 20
PLAN_RESOLUTION_M = 250.0

#: Runs ``dropsim`` from the tree on PYTHONPATH (the console script may belong to another).
CLI = "import sys; sys.argv[0] = 'dropsim'; from dropsim.cli import main; sys.exit(main())"

MEASUREMENTS = ("cpu", "plan", "startup", "campaign")


# -- children (run in a fresh interpreter with PYTHONPATH at one tree) -------------------------


def _check_tree(tree: Path) -> None:
    """Fail unless ``dropsim`` was imported from ``tree`` (not from an installed copy)."""
    import dropsim

    where = Path(dropsim.__file__).resolve().parent
    if where != tree.resolve() / "dropsim":
        raise SystemExit(f"dropsim imported from {where}, expected {tree}/dropsim")


def _engine_kwargs(function: Callable[..., Any], engine: str | None) -> dict[str, Any]:
    if engine is None:
        return {}
    if "engine" not in inspect.signature(function).parameters:
        raise SystemExit(f"{function.__qualname__} of this tree takes no engine")
    return {"engine": engine}


def _child_cpu(tree: Path, batches: int, batch_drops: int, engine: str | None) -> dict[str, Any]:
    from dropsim.io.scenario_reader import load_scenario
    from dropsim.sim import simulate_drop

    kwargs = _engine_kwargs(simulate_drop, engine)
    scenario = load_scenario(tree / SCENARIO)
    seed = scenario.campaign.root_seed
    warm = scenario.sample(seed, 0)
    simulate_drop(warm.config, warm.rng, **kwargs)
    values = []
    impacts = []
    for b in range(batches):
        first = 1 + b * batch_drops
        samples = [scenario.sample(seed, i) for i in range(first, first + batch_drops)]
        c0 = time.process_time()
        results = [simulate_drop(s.config, s.rng, **kwargs) for s in samples]
        values.append(1e3 * (time.process_time() - c0) / batch_drops)
        impacts += [
            (r.status, float(r.impact_north_m).hex(), float(r.impact_east_m).hex()) for r in results
        ]
    fingerprint = hashlib.sha256(repr(impacts).encode()).hexdigest()[:16]
    return {"values": values, "impacts": fingerprint}


def _child_plan(tree: Path, engine: str | None) -> dict[str, Any]:
    from dropsim.campaign.plan import PlanSettings, plan_release
    from dropsim.io.scenario_reader import load_scenario
    from dropsim.sim import simulate_drop

    scenario = load_scenario(tree / SCENARIO)
    warm = scenario.sample(scenario.campaign.root_seed, 0)
    simulate_drop(warm.config, warm.rng, **_engine_kwargs(simulate_drop, engine))
    settings = PlanSettings(
        drops_per_point=PLAN_DROPS_PER_POINT,
        resolution_m=PLAN_RESOLUTION_M,
        root_seed=scenario.campaign.root_seed,
    )
    with tempfile.TemporaryDirectory() as tmp:
        before = os.times()
        t0 = time.perf_counter()
        result = plan_release(
            scenario,
            settings,
            out_dir=Path(tmp) / "plan",
            jobs=1,
            **_engine_kwargs(plan_release, engine),
        )
        wall = time.perf_counter() - t0
        after = os.times()
    cpu = sum(getattr(after, k) - getattr(before, k) for k in _CPU_FIELDS)
    drops = result.n_flown + (0 if result.anchor is None else result.anchor.drops)
    return {"values": [1e3 * cpu / drops], "drops": drops, "wall_s": wall}


_CPU_FIELDS = ("user", "system", "children_user", "children_system")


def _child(argv: list[str]) -> None:
    kind, tree_arg, options = argv[0], argv[1], json.loads(argv[2])
    tree = Path(tree_arg)
    _check_tree(tree)
    if kind == "cpu":
        out = _child_cpu(tree, options["batches"], options["batch_drops"], options["engine"])
    elif kind == "plan":
        out = _child_plan(tree, options["engine"])
    else:
        raise SystemExit(f"unknown child {kind!r}")
    print(json.dumps(out))


# -- the parent ----------------------------------------------------------------------------------


@dataclass
class Tree:
    """One side of the comparison."""

    label: str
    path: Path
    engine: str | None  # passed to this tree (None: its defaults)
    cli_engine: bool  # its ``dropsim run`` takes ``--engine``

    def env(self, **extra: str) -> dict[str, str]:
        env = {k: v for k, v in os.environ.items() if k not in _CLEARED_ENV}
        env["PYTHONPATH"] = str(self.path)
        env.update(extra)
        return env

    def cli_options(self) -> list[str]:
        return ["--engine", self.engine] if self.engine is not None and self.cli_engine else []


#: Not inherited by the children: each tree's numba cache is its own ``__pycache__`` folders,
#: and a warm start finds the bytecode (``.pyc``) that the warm-up run wrote there.
_CLEARED_ENV = ("PYTHONPATH", "NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT", "PYTHONDONTWRITEBYTECODE")


@dataclass
class Series:
    """One measurement's values for both trees."""

    title: str
    unit: str
    target: str  # how the issue states it
    check: Callable[[float, float], bool] | None  # (base median, current median) -> met
    values: dict[str, list[float]] = field(default_factory=lambda: {"base": [], "current": []})


def _run(cmd: list[str], tree: Tree, cwd: Path, **env: str) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(
        cmd, capture_output=True, text=True, check=False, cwd=cwd, env=tree.env(**env)
    )
    if done.returncode != 0:
        raise SystemExit(
            f"{tree.label} tree: {' '.join(cmd[:3])}... failed (exit {done.returncode}):\n"
            f"{done.stderr.strip()[-3000:]}"
        )
    return done


def _child_values(kind: str, tree: Tree, options: dict[str, Any]) -> dict[str, Any]:
    options = {**options, "engine": tree.engine}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", kind, str(tree.path)]
    with tempfile.TemporaryDirectory() as tmp:
        done = _run([*cmd, json.dumps(options)], tree, Path(tmp))
    result: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def _cli_wall_s(tree: Tree, drops: int, jobs: int, cold: bool = False) -> float:
    """Wall time of ``dropsim run <scenario> --drops N --jobs J`` in a fresh interpreter [s]."""
    with tempfile.TemporaryDirectory() as tmp:
        env = {}
        if cold:  # empty caches: numba's, and dropsim's own (the trim's, where it has one)
            for name, folder in (("NUMBA_CACHE_DIR", "numba"), ("DROPSIM_CACHE_DIR", "dropsim")):
                (Path(tmp) / folder).mkdir()
                env[name] = str(Path(tmp) / folder)
        cmd = [sys.executable, "-c", CLI, "run", str(tree.path / SCENARIO)]
        cmd += ["--drops", str(drops), "--jobs", str(jobs), "--out", str(Path(tmp) / "out")]
        cmd += ["--quiet", *tree.cli_options()]
        t0 = time.perf_counter()
        _run(cmd, tree, Path(tmp), **env)
        return time.perf_counter() - t0


def _git(*args: str) -> str:
    done = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"git {' '.join(args)}: {done.stderr.strip()}")
    return done.stdout.strip()


def _takes_cli_engine(tree: Path) -> bool:
    cmd = [sys.executable, "-c", CLI, "run", "--help"]
    env = {k: v for k, v in os.environ.items() if k not in _CLEARED_ENV}
    env["PYTHONPATH"] = str(tree)
    env["COLUMNS"] = "200"
    done = subprocess.run(cmd, capture_output=True, text=True, check=False, env=env)
    return "--engine" in done.stdout


def _fmt(x: float) -> str:
    return f"{x:.3g}" if x < 100 else f"{x:.0f}"


def _report(series: list[Series]) -> None:
    print(
        f"\n{'measurement':34s} {'base med (min)':>17s} {'current med (min)':>18s} "
        f"{'ratio med (min)':>16s}  target"
    )
    for s in series:
        base, cur = s.values["base"], s.values["current"]
        if not base or not cur:
            continue
        bm, cm = statistics.median(base), statistics.median(cur)
        ratio = f"{cm / bm:.3f} ({min(cur) / min(base):.3f})"
        met = "" if s.check is None else ("  met" if s.check(bm, cm) else "  NOT met")
        print(
            f"{s.title + ' [' + s.unit + ']':34s} {_fmt(bm):>8s} ({_fmt(min(base)):>6s}) "
            f"{_fmt(cm):>9s} ({_fmt(min(cur)):>6s}) {ratio:>16s}  {s.target}{met}"
        )
    n = {s.title: (len(s.values["base"]), len(s.values["current"])) for s in series}
    print("values per tree: " + ", ".join(f"{k} {a}/{b}" for k, (a, b) in n.items() if a))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--base", default=DEFAULT_BASE, help=f"git revision (default {DEFAULT_BASE})"
    )
    parser.add_argument("--rounds", type=int, default=3, help="base/current pairs (default 3)")
    parser.add_argument(
        "--only", default=None, help=f"comma-separated subset of {','.join(MEASUREMENTS)}"
    )
    parser.add_argument("--full", action="store_true", help="also the 10,000-drop campaigns")
    parser.add_argument(
        "--drops", type=int, default=None, help="drops of the campaign runs (implies campaign)"
    )
    parser.add_argument("--jobs", type=int, default=2, help="jobs of the campaign runs")
    parser.add_argument("--batches", type=int, default=3, help="cpu: batches a child flies")
    parser.add_argument("--batch-drops", type=int, default=20, help="cpu: drops a batch")
    parser.add_argument("--no-cold", action="store_true", help="startup: warm runs only")
    parser.add_argument("--profile-drops", type=int, default=100, help="0: no profile table")
    parser.add_argument("--engine", default=None, help="engine for the current tree only")
    parser.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _child(args.child)
        return 0

    chosen = ["cpu", "plan", "startup"]
    if args.full or args.drops is not None:
        chosen.append("campaign")
    if args.only is not None:
        chosen = [m.strip() for m in args.only.split(",") if m.strip()]
        unknown = sorted(set(chosen) - set(MEASUREMENTS))
        if unknown:
            parser.error(f"--only: unknown {', '.join(unknown)}; expected {MEASUREMENTS}")
    if args.rounds < 1 or args.batches < 1 or args.batch_drops < 1:
        parser.error("--rounds, --batches and --batch-drops must be >= 1")
    campaign_drops = 10_000 if args.drops is None else args.drops

    try:
        base_rev = _git("rev-parse", "--verify", "--quiet", f"{args.base}^{{commit}}")
    except SystemExit:
        parser.error(f"--base: {args.base!r} is not a commit of {ROOT}")
    head = _git("rev-parse", "--short", "HEAD")
    dirty = (
        " + uncommitted changes" if _git("status", "--porcelain", "--untracked-files=no") else ""
    )
    print(f"base:    {args.base} = {_git('log', '-1', '--format=%h %s', base_rev)}")
    print(f"current: {ROOT} at {head}{dirty}")
    print(f"python:  {sys.executable} ({sys.version.split()[0]}), cores: {os.cpu_count()}")
    print(f"rounds: {args.rounds}, measurements: {', '.join(chosen)}")
    print(f"load average at start: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")

    with tempfile.TemporaryDirectory(prefix="dropsim-base-") as tmp:
        base_path = Path(tmp) / "tree"
        _git("worktree", "add", "--detach", str(base_path), base_rev)
        try:
            current = Tree("current", ROOT, args.engine, _takes_cli_engine(ROOT))
            base = Tree("base", base_path, None, False)
            if args.engine is not None and not current.cli_engine:
                print(f"note: the current tree's dropsim run takes no --engine ({args.engine})")
            series = _measure(args, chosen, campaign_drops, base, current)
        finally:
            _git("worktree", "remove", "--force", str(base_path))
    _report(series)
    print(f"load average at the end: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")

    if args.profile_drops > 0:
        n = args.profile_drops
        print(f"\nprofile of the current tree (benchmarks/profile_drop.py --drops {n}):")
        cmd = [sys.executable, str(ROOT / "benchmarks" / "profile_drop.py")]
        done = _run([*cmd, "--drops", str(n)], current, ROOT)
        print(done.stdout.rstrip())
    return 0


def _measure(
    args: argparse.Namespace, chosen: list[str], campaign_drops: int, base: Tree, current: Tree
) -> list[Series]:
    """The rounds: every chosen measurement, base then current, in each round."""
    impacts: set[str] = set()  # fingerprints of the cpu children's results
    plan_drops: set[int] = set()  # the drops each plan flew

    def cpu(tree: Tree) -> list[float]:
        options = {"batches": args.batches, "batch_drops": args.batch_drops}
        out = _child_values("cpu", tree, options)
        impacts.add(out["impacts"])
        values: list[float] = out["values"]
        return values

    def plan(tree: Tree) -> list[float]:
        out = _child_values("plan", tree, {})
        plan_drops.add(out["drops"])
        values: list[float] = out["values"]
        return values

    issue_case = (campaign_drops, args.jobs) == (10_000, 2)  # the target is for this case
    steps = [
        (
            "cpu",
            Series("CPU per paper drop", "ms", "ratio <= 0.3", lambda b, c: c <= 0.3 * b),
            cpu,
        ),
        (
            "campaign",
            Series(
                f"run --drops {campaign_drops} --jobs {args.jobs}",
                "s",
                "ratio <= 0.38" if issue_case else "(ratio <= 0.38 at 10,000 drops, --jobs 2)",
                (lambda b, c: c <= 0.38 * b) if issue_case else None,
            ),
            lambda tree: [_cli_wall_s(tree, campaign_drops, args.jobs)],
        ),
        (
            "plan",
            Series("plan: CPU per drop", "ms", "ratio <= 0.3", lambda b, c: c <= 0.3 * b),
            plan,
        ),
        (
            "startup",
            Series("run --drops 1, warm", "s", "current <= 1.0 s", lambda b, c: c <= 1.0),
            lambda tree: [_cli_wall_s(tree, 1, 1)],
        ),
        (
            "startup" if not args.no_cold else "",
            Series("run --drops 1, cold caches", "s", "(none)", None),
            lambda tree: [_cli_wall_s(tree, 1, 1, cold=True)],
        ),
    ]
    steps = [step for step in steps if step[0] in chosen]
    trees = (base, current)
    if {"startup", "campaign"} & set(chosen):
        for tree in trees:  # fills each tree's numba cache (and its .pyc files)
            _cli_wall_s(tree, 1, 1)
    for r in range(args.rounds):
        print(f"round {r + 1}/{args.rounds} ...", flush=True)
        for _, series, measure in steps:
            for tree in trees:
                series.values[tree.label] += measure(tree)
    if impacts:
        same = "identical" if len(impacts) == 1 else "NOT identical"
        print(f"cpu: the drops' statuses and impact points in the two trees are {same}")
    if plan_drops:
        flown = " and ".join(str(n) for n in sorted(plan_drops))
        print(f"plan: {flown} drops flown{' in both trees' if len(plan_drops) == 1 else ''}")
    return [series for _, series, _ in steps]


if __name__ == "__main__":
    sys.exit(main())
