"""Benchmark of whole campaigns: parallel efficiency, worker start-up, peak memory.

Prints, for a scenario (default ``scenarios/slegers2011_montecarlo.yaml``, the paper's
Monte Carlo case of section 6, Fig. 9):

- throughput at ``--jobs 1`` and ``--jobs J`` (default 2) for ``--drops N`` (default 10,000)
  drops: wall time, CPU milliseconds per drop (the campaign's process and its workers), the
  parallel efficiency ``T(jobs 1) / (J T(jobs J))`` of the wall times (each pair of runs
  alternates, ``--repeats`` times; the median is the figure), and where the parallel run's
  time goes: the campaign process's own CPU, the time to its first part, each worker's
  busy span (from the first to the last time its CPU clock moved) and the wait at the end
  between the first worker going idle and the last part, and the final table and
  statistics after the last part;
- worker start-up: the CPU and wall time a fresh interpreter takes from unpickling its
  first task (which imports what a worker imports) to its first row, less one drop, and the
  peak resident memory of such a worker;
- with ``--crossover``, the wall time of small campaigns at ``--jobs 1`` and ``--jobs 2``,
  which sets ``parallel.MIN_DROPS_FOR_WORKERS`` (below it, ``--jobs -1`` runs in one process);
- with ``--memory``, the peak resident memory of the whole process tree (the campaign's
  process, its workers and loky's resource tracker, summed at each sample) at ``--jobs J``
  for 10,000 and 100,000 drops (``--memory-drops``), and their ratio.

Each campaign runs in a fresh interpreter. A thread samples the process tree's
``/proc/<pid>/status`` (VmRSS, VmHWM) and ``/proc/<pid>/stat`` (CPU clock) every
``--sample-s`` seconds; the tree's peak is the largest sum of VmRSS seen (a sample can miss
a short peak, so each process's own high-water mark VmHWM is printed too). On a machine
shared with other work, wall times and even CPU times move with the load (contention for the
cores and caches): the efficiency is only meaningful on an idle machine; the load average is
printed before and after.

Run:  python benchmarks/campaign.py                      (10,000 paper drops, about 6 min on
                                                           two idle cores)
      python benchmarks/campaign.py --drops 2000 --repeats 3
      python benchmarks/campaign.py --scenario scenarios/slegers2011_fig7.yaml   (a short drop)
      python benchmarks/campaign.py --memory --skip-throughput   (10,000 and 100,000 drops)
      python benchmarks/campaign.py --crossover --skip-throughput
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"
CLOCK_TICK_S = 1.0 / os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 0.01


# -- the process tree --------------------------------------------------------------------------


def _descendants(pid: int) -> list[int]:
    """``pid``'s child processes and theirs (Linux ``/proc/<pid>/task/<tid>/children``)."""
    out: list[int] = []
    todo = [pid]
    while todo:
        p = todo.pop()
        try:
            tids = os.listdir(f"/proc/{p}/task")
        except OSError:
            continue
        for tid in tids:
            try:
                kids = [int(k) for k in Path(f"/proc/{p}/task/{tid}/children").read_text().split()]
            except (OSError, ValueError):
                continue
            out.extend(kids)
            todo.extend(kids)
    return out


def _status_kib(pid: int) -> tuple[int, int]:
    """(VmRSS, VmHWM) of ``pid`` [KiB]; (0, 0) once it is gone."""
    rss = hwm = 0
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                rss = int(line.split()[1])
            elif line.startswith("VmHWM:"):
                hwm = int(line.split()[1])
    except (OSError, ValueError):
        pass
    return rss, hwm


def _cpu_s(pid: int) -> float | None:
    """User and system CPU of ``pid`` [s] (``/proc/<pid>/stat``), or None once it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) * CLOCK_TICK_S


class TreeSampler:
    """Samples this process and its descendants in a thread: the largest summed VmRSS, each
    process's VmHWM, and for each descendant the first and last time its CPU clock moved."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self.t0 = time.perf_counter()
        self.peak_tree_kib = 0
        self.hwm_kib: dict[int, int] = {}
        self.cpu: dict[int, float] = {}
        self.busy: dict[int, list[float]] = {}  # pid -> [first, last] time its CPU moved [s]
        self.spans_frozen = False  # set once the campaign has returned: workers' exit is not work
        self.own_cpu_s = 0.0  # this thread's CPU [s], taken out of the campaign process's
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> TreeSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.sample()

    def _run(self) -> None:
        while not self._stop.wait(self.period_s):
            self.sample()
        self.own_cpu_s = time.thread_time()

    def sample(self) -> None:
        me = os.getpid()
        now = time.perf_counter() - self.t0
        total = 0
        for pid in [me, *_descendants(me)]:
            rss, hwm = _status_kib(pid)
            total += rss
            if hwm:  # the last reading: exec resets VmHWM, so a worker read between its fork
                # and its exec (still the campaign process's image) does not count as its peak
                self.hwm_kib[pid] = hwm
            if pid == me:
                continue
            cpu = _cpu_s(pid)
            if cpu is None:
                continue
            if cpu > self.cpu.get(pid, 0.0) and not self.spans_frozen:
                span = self.busy.setdefault(pid, [now, now])
                span[1] = now
            self.cpu[pid] = cpu
        self.peak_tree_kib = max(self.peak_tree_kib, total)


# -- one campaign, in a fresh interpreter -------------------------------------------------------


def _child(scenario_path: Path, n_drops: int, jobs: int, out_dir: Path, period_s: float) -> None:
    """Run one campaign and print its measurements as JSON (runs in a fresh interpreter)."""
    from joblib.externals.loky import get_reusable_executor

    from dropsim.campaign.runner import Progress, run_campaign
    from dropsim.io.scenario_reader import load_scenario

    scenario = load_scenario(scenario_path)
    parts: list[float] = []

    def progress(p: Progress) -> None:
        if p.n_run:
            parts.append(time.perf_counter())

    before = os.times()
    with TreeSampler(period_s) as tree:
        t0 = time.perf_counter()
        summary = run_campaign(
            scenario,
            n_drops=n_drops,
            root_seed=scenario.campaign.root_seed,
            jobs=jobs,
            out_dir=out_dir,
            progress=progress,
        )
        wall = time.perf_counter() - t0
        tree.sample()
        tree.spans_frozen = True
        mid = os.times()
        get_reusable_executor().shutdown(wait=True)  # reap the workers: their rusage counts now
    after = os.times()
    mid_cpu = mid.user + mid.system - tree.own_cpu_s  # the sampler's CPU is not the campaign's
    cpu = (
        (after.user - before.user)
        + (after.system - before.system)
        + (after.children_user - before.children_user)
        + (after.children_system - before.children_system)
        - tree.own_cpu_s
    )
    me = os.getpid()
    # loky's resource tracker uses no CPU to speak of: the workers are the ones that did
    workers = {p: span for p, span in tree.busy.items() if tree.cpu.get(p, 0.0) > 0.5}
    start = t0 - tree.t0
    print(
        json.dumps(
            {
                "n_drops": n_drops,
                "jobs": jobs,
                "wall_s": wall,
                "cpu_s": cpu,
                "parent_cpu_s": mid_cpu - (before.user + before.system),
                "sampler_cpu_s": tree.own_cpu_s,
                "n_parts": len(parts),
                "first_part_s": parts[0] - t0 if parts else None,
                "last_part_s": parts[-1] - t0 if parts else None,
                "worker_busy_s": sorted([s - start, e - start] for s, e in workers.values()),
                "n_failed": summary.n_failed,
                "cep_m": summary.stats.cep_m,
                "tree_peak_rss_mib": tree.peak_tree_kib / 1024,
                "parent_peak_rss_mib": tree.hwm_kib.get(me, 0) / 1024,
                "worker_peak_rss_mib": max(
                    (h for p, h in tree.hwm_kib.items() if p != me), default=0
                )
                / 1024,
                "sum_of_peaks_mib": sum(tree.hwm_kib.values()) / 1024,
                "table_mib": (out_dir / "impacts.parquet").stat().st_size / 2**20,
            }
        )
    )


def _measure(scenario: Path, n_drops: int, jobs: int, period_s: float) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "campaign"
        cmd = [sys.executable, __file__, "--child", str(scenario), str(n_drops), str(jobs),
               str(out), str(period_s)]  # fmt: skip
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise SystemExit(f"benchmark child failed:\n{done.stderr}")
        result: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
        return result


# -- worker start-up ----------------------------------------------------------------------------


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
                "rss_mib": _status_kib(os.getpid())[1] / 1024,
                "heavy_imports": heavy,
            }
        )
    )


def _measure_startup(scenario_path: Path, repeats: int) -> list[dict[str, Any]]:
    """Worker start-up, each in a fresh interpreter, with the task a campaign sends."""
    import pickle

    from dropsim.campaign import drops, parallel
    from dropsim.io.scenario_reader import load_scenario

    scenario = load_scenario(scenario_path)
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


# -- reports ------------------------------------------------------------------------------------


def _load() -> str:
    return " ".join(f"{x:.1f}" for x in os.getloadavg())


def _run_line(r: dict[str, Any]) -> str:
    return (
        f"--jobs {r['jobs']}: {r['wall_s']:7.2f} s wall, "
        f"{1e3 * r['cpu_s'] / r['n_drops']:6.2f} CPU ms/drop, "
        f"campaign process {r['parent_cpu_s']:5.2f} s CPU, {r['n_parts']} parts, "
        f"{r['n_failed']} failed"
    )


def _where_time_goes(r: dict[str, Any]) -> list[str]:
    """The parallel run's time line: first part, workers' busy spans, the end."""
    lines = [
        f"    first part at {r['first_part_s']:.2f} s, last at {r['last_part_s']:.2f} s, "
        f"campaign done at {r['wall_s']:.2f} s (final table and statistics "
        f"{r['wall_s'] - r['last_part_s']:.2f} s)"
    ]
    spans = r["worker_busy_s"]
    for k, (s, e) in enumerate(spans):
        lines.append(f"    worker {k}: busy {s:6.2f} to {e:7.2f} s")
    if len(spans) > 1:
        ends = sorted(e for _, e in spans)
        lines.append(
            f"    end wait: first worker idle at {ends[0]:.2f} s, last at {ends[-1]:.2f} s "
            f"({ends[-1] - ends[0]:.2f} s, sampled every --sample-s)"
        )
    return lines


def _throughput(args: argparse.Namespace) -> None:
    print(
        f"\nthroughput, {args.drops} drops, --jobs 1 and --jobs {args.jobs}, alternating "
        f"{args.repeats} times (wall times include worker start-up and the final table):"
    )
    effs = []
    for k in range(args.repeats):
        one = _measure(args.scenario, args.drops, 1, args.sample_s)
        many = _measure(args.scenario, args.drops, args.jobs, args.sample_s)
        eff = one["wall_s"] / (args.jobs * many["wall_s"])
        effs.append(eff)
        print(f"  run {k + 1}  (load average now {_load()})")
        print(f"    {_run_line(one)}")
        print(f"    {_run_line(many)}")
        print("\n".join(_where_time_goes(many)))
        print(f"    parallel efficiency T(jobs 1) / ({args.jobs} T(jobs {args.jobs})): {eff:.3f}")
    print(
        f"  parallel efficiency, median of {len(effs)}: {statistics.median(effs):.3f} "
        f"(each: {', '.join(f'{e:.3f}' for e in effs)})"
    )


def _memory(args: argparse.Namespace) -> None:
    print(f"\npeak resident memory of the process tree (--jobs {args.jobs}):")
    peaks = {}
    for n in args.memory_drops:
        r = _measure(args.scenario, n, args.jobs, args.sample_s)
        peaks[n] = r["tree_peak_rss_mib"]
        print(
            f"  {n:7d} drops: tree {r['tree_peak_rss_mib']:6.1f} MiB (sum of each process's "
            f"peak {r['sum_of_peaks_mib']:6.1f}), campaign process {r['parent_peak_rss_mib']:6.1f}"
            f" MiB, largest worker {r['worker_peak_rss_mib']:6.1f} MiB, impacts.parquet "
            f"{r['table_mib']:5.2f} MiB   ({n / r['wall_s']:.1f} drops/s, {r['n_failed']} failed)"
        )
    sizes = sorted(peaks)
    if len(sizes) > 1:
        small, large = sizes[0], sizes[-1]
        print(
            f"  tree peak at {large} drops / at {small}: {peaks[large] / peaks[small]:.3f} "
            "(aim: at most 1.10)"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=SCENARIO, help="scenario file")
    parser.add_argument("--drops", type=int, default=10_000, help="drops of each throughput run")
    parser.add_argument("--jobs", type=int, default=2, help="workers of the parallel runs")
    parser.add_argument("--repeats", type=int, default=1, help="alternating throughput pairs")
    parser.add_argument("--skip-throughput", action="store_true", help="no throughput runs")
    parser.add_argument("--startup", type=int, default=3, help="worker start-ups to measure")
    parser.add_argument(
        "--crossover", action="store_true", help="small campaigns at --jobs 1 and 2"
    )
    parser.add_argument(
        "--crossover-drops", type=int, nargs="+", default=[50, 100, 200, 400, 800, 1600],
        metavar="N", help="their sizes (a cheaper drop moves the crossover up)",
    )  # fmt: skip
    parser.add_argument(
        "--memory", action="store_true", help="process tree's peak memory (--memory-drops)"
    )
    parser.add_argument(
        "--memory-drops", type=int, nargs="+", default=[10_000, 100_000], metavar="N"
    )
    parser.add_argument("--sample-s", type=float, default=0.1, help="sampling period [s]")
    parser.add_argument("--child", nargs=5, help=argparse.SUPPRESS)
    parser.add_argument("--startup-child", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        path, n, jobs, out, period = args.child
        _child(Path(path), int(n), int(jobs), Path(out), float(period))
        return
    if args.startup_child:
        _startup_child(args.startup_child)
        return

    args.scenario = args.scenario.resolve()
    print(f"scenario: {args.scenario}  cores: {os.cpu_count()}")
    print(f"load average at start: {_load()}")
    if not args.skip_throughput:
        _throughput(args)

    if args.startup:
        print(
            "\nworker start-up (fresh interpreter: unpickle the first task, fly it, less one drop):"
        )
        for r in _measure_startup(args.scenario, args.startup):
            print(
                f"  {r['startup_cpu_s']:5.2f} s CPU, {r['startup_wall_s']:5.2f} s wall, "
                f"peak {r['rss_mib']:6.1f} MiB   (one drop: {1e3 * r['drop_cpu_s']:.1f} ms CPU; "
                "imports of pandas/pyarrow/matplotlib/scipy.optimize: "
                f"{r['heavy_imports'] or 'none'})"
            )

    if args.crossover:
        print("\nsmall campaigns, wall time (sets parallel.MIN_DROPS_FOR_WORKERS):")
        for n in args.crossover_drops:
            one = _measure(args.scenario, n, 1, args.sample_s)
            two = _measure(args.scenario, n, 2, args.sample_s)
            print(
                f"  {n:4d} drops: --jobs 1 {one['wall_s']:5.2f} s, --jobs 2 {two['wall_s']:5.2f} s"
            )

    if args.memory:
        _memory(args)
    print(f"\nload average at the end: {_load()}")


if __name__ == "__main__":
    main()
