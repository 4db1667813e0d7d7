"""Benchmark of whole campaigns of the paper's Monte Carlo scenario (section 6, Fig. 9).

Prints, for ``scenarios/slegers2011_montecarlo.yaml``:

- throughput at ``--jobs 1`` and ``--jobs 2``: drops per second of wall time and CPU
  milliseconds per drop (this process and its worker processes together), and the parallel
  efficiency (the ``--jobs 2`` rate over twice the ``--jobs 1`` rate);
- worker start-up: the CPU and wall time a fresh interpreter takes from unpickling its
  first task (which imports what a worker imports) to its first row, less one drop, and the
  peak resident memory of such a worker;
- with ``--crossover``, the wall time of small campaigns at ``--jobs 1`` and ``--jobs 2``,
  which sets ``parallel.MIN_DROPS_FOR_WORKERS`` (below it, ``--jobs -1`` runs in one process);
- peak resident memory of the campaign process and of its largest worker for 1,000 and
  10,000 drops, showing that the parent's memory does not grow with the campaign beyond the
  impacts table (chunks are written to disk as they arrive).

Each measurement runs in a fresh interpreter, because peak RSS (``getrusage``'s
``ru_maxrss``) is a high-water mark of a process's whole life. Worker CPU time and peak RSS
come from ``RUSAGE_CHILDREN``, which counts workers once they have exited; the child shuts
its loky workers down before reporting. Linux keeps ``ru_maxrss`` across fork and exec, so
that "largest worker" is at least the campaign process's size when it started its workers;
the start-up part reads a worker's own peak (``VmHWM``) instead. On a machine shared with
other work, wall times and even CPU times move with the load (contention for the cores and
caches); say so when quoting them.

Run:  python benchmarks/campaign.py            (about 5 minutes on two cores)
      python benchmarks/campaign.py --small    (1,000 drops only for the memory part)
      python benchmarks/campaign.py --crossover --skip-memory
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"


def _child(n_drops: int, jobs: int, out_dir: Path) -> None:
    """Run one campaign and print its measurements as JSON (runs in a fresh interpreter)."""
    from joblib.externals.loky import get_reusable_executor

    from dropsim.campaign.runner import run_campaign
    from dropsim.io.scenario_reader import load_scenario

    scenario = load_scenario(SCENARIO)
    before = os.times()
    t0 = time.perf_counter()
    summary = run_campaign(
        scenario,
        n_drops=n_drops,
        root_seed=scenario.campaign.root_seed,
        jobs=jobs,
        out_dir=out_dir,
    )
    wall = time.perf_counter() - t0
    get_reusable_executor().shutdown(wait=True)  # reap the workers: their rusage counts now
    after = os.times()
    cpu = (
        (after.user - before.user)
        + (after.system - before.system)
        + (after.children_user - before.children_user)
        + (after.children_system - before.children_system)
    )
    kib = 1024  # ru_maxrss is in KiB on Linux
    print(
        json.dumps(
            {
                "n_drops": n_drops,
                "jobs": jobs,
                "wall_s": wall,
                "cpu_s": cpu,
                "n_failed": summary.n_failed,
                "cep_m": summary.stats.cep_m,
                "parent_peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / kib,
                "worker_peak_rss_mib": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / kib,
                "table_mib": (out_dir / "impacts.parquet").stat().st_size / 2**20,
            }
        )
    )


def _startup_child(task_path: Path) -> None:
    """As a fresh worker: unpickle the task, fly it, fly one more drop; print JSON."""
    import pickle

    w0, c0 = time.perf_counter(), time.process_time()
    fn, scenario, seed, ids, *setup = pickle.loads(task_path.read_bytes())
    fn(scenario, seed, ids, *setup)
    w1, c1 = time.perf_counter(), time.process_time()
    fn(scenario, seed, [i + 1 for i in ids], *setup)
    w2, c2 = time.perf_counter(), time.process_time()
    heavy = [m for m in ("pandas", "pyarrow", "matplotlib", "scipy.optimize") if m in sys.modules]
    print(
        json.dumps(
            {
                "startup_cpu_s": (c1 - c0) - (c2 - c1),
                "startup_wall_s": (w1 - w0) - (w2 - w1),
                "drop_cpu_s": c2 - c1,
                "rss_mib": _own_peak_rss_mib(),
                "heavy_imports": heavy,
            }
        )
    )


def _own_peak_rss_mib() -> float:
    """This process's own peak resident memory [MiB]: ``VmHWM``, which exec resets.

    Not ``ru_maxrss``: on Linux that high-water mark survives fork and exec, so a process
    started by a large one reports at least its parent's size.
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _measure_startup(repeats: int) -> list[dict[str, Any]]:
    """Worker start-up, each in a fresh interpreter, with the task a campaign sends."""
    import pickle

    from dropsim.campaign import drops, parallel
    from dropsim.io.scenario_reader import load_scenario

    scenario = load_scenario(SCENARIO)
    seed = scenario.campaign.root_seed
    setup = drops.campaign_setup(scenario, seed, 0)
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        task = Path(tmp) / "task.pkl"
        task.write_bytes(pickle.dumps((parallel.run_chunk, scenario, seed, [0], setup)))
        for _ in range(repeats):
            cmd = [sys.executable, __file__, "--startup-child", str(task)]
            done = subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=tmp)
            if done.returncode != 0:
                raise SystemExit(f"start-up child failed:\n{done.stderr}")
            out.append(json.loads(done.stdout.strip().splitlines()[-1]))
    return out


def _measure(n_drops: int, jobs: int) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "campaign"
        cmd = [sys.executable, __file__, "--child", str(n_drops), str(jobs), str(out)]
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise SystemExit(f"benchmark child failed:\n{done.stderr}")
        result: dict[str, float] = json.loads(done.stdout.strip().splitlines()[-1])
        return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", action="store_true", help="memory part at 1,000 drops only")
    parser.add_argument(
        "--throughput-drops", type=int, default=500, help="drops of each throughput run"
    )
    parser.add_argument(
        "--crossover", action="store_true", help="small campaigns at --jobs 1 and 2"
    )
    parser.add_argument("--skip-memory", action="store_true", help="no 1,000/10,000-drop runs")
    parser.add_argument("--child", nargs=3, metavar=("N", "JOBS", "OUT"), help=argparse.SUPPRESS)
    parser.add_argument("--startup-child", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        _child(int(args.child[0]), int(args.child[1]), Path(args.child[2]))
        return
    if args.startup_child:
        _startup_child(args.startup_child)
        return

    print(f"scenario: {SCENARIO.relative_to(ROOT)}  cores: {os.cpu_count()}")
    print(f"load average at start: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    print("\nthroughput (wall time includes worker start-up and the final table):")
    rates = {}
    for jobs in (1, 2):
        r = _measure(args.throughput_drops, jobs)
        rates[jobs] = r["n_drops"] / r["wall_s"]
        print(
            f"  --jobs {jobs}: {rates[jobs]:7.1f} drops/s   "
            f"{1e3 * r['cpu_s'] / r['n_drops']:6.1f} CPU ms/drop   "
            f"({r['n_drops']} drops in {r['wall_s']:.1f} s, {r['n_failed']} failed)"
        )
    print(f"  parallel efficiency at --jobs 2: {rates[2] / (2 * rates[1]):.0%}")

    print("\nworker start-up (fresh interpreter: unpickle the first task, fly it, less one drop):")
    for r in _measure_startup(3):
        print(
            f"  {r['startup_cpu_s']:5.2f} s CPU, {r['startup_wall_s']:5.2f} s wall, "
            f"peak {r['rss_mib']:6.1f} MiB   (one drop: {1e3 * r['drop_cpu_s']:.1f} ms CPU; "
            f"imports of pandas/pyarrow/matplotlib/scipy.optimize: {r['heavy_imports'] or 'none'})"
        )

    if args.crossover:
        print("\nsmall campaigns, wall time (sets parallel.MIN_DROPS_FOR_WORKERS):")
        for n in (50, 100, 150, 200, 400):
            one, two = _measure(n, 1), _measure(n, 2)
            print(
                f"  {n:4d} drops: --jobs 1 {one['wall_s']:5.2f} s, --jobs 2 {two['wall_s']:5.2f} s"
            )

    if args.skip_memory:
        return
    sizes = (1_000,) if args.small else (1_000, 10_000)
    print("\npeak resident memory (--jobs 2):")
    for n in sizes:
        r = _measure(n, 2)
        print(
            f"  {n:6d} drops: campaign process {r['parent_peak_rss_mib']:6.1f} MiB, "
            f"largest worker {r['worker_peak_rss_mib']:6.1f} MiB, "
            f"impacts.parquet {r['table_mib']:5.2f} MiB   "
            f"({n / r['wall_s']:.1f} drops/s, CEP {r['cep_m']:.2f} m, {r['n_failed']} failed)"
        )


if __name__ == "__main__":
    main()
