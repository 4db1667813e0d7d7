"""Fly the determinism test's drops in this process, as one variant of tests/test_determinism.py.

Usage: ``python tests/determinism_child.py OUT_DIR N_DROPS ORDER JOBS BACKEND [--trap]``

- ORDER ``dropsim`` imports dropsim before numpy, ``numpy`` numpy (and scipy) first;
- JOBS and BACKEND (``loky`` or ``dask``: one local cluster for the three) are the
  campaign's;
- ``--trap`` makes every later call into BLAS or LAPACK kill the process
  (tests/blas_trap.py) while the campaign loads its scenario, computes its set-up and flies
  its drops (and lets the final table and its statistics use them again).

Each scenario of :data:`SCENARIOS` is flown into ``OUT_DIR/<scenario name>/``.
"""

from __future__ import annotations

import faulthandler
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCENARIOS = (
    "slegers2011_montecarlo_gusts.yaml",
    "slegers2011_montecarlo_adaptive.yaml",
    "example_site.yaml",
)


def main() -> None:
    out, n_drops, order, jobs, backend = sys.argv[1:6]
    trap = "--trap" in sys.argv[6:]
    faulthandler.enable()  # a trapped BLAS call prints the Python line that made it
    if order == "numpy":
        import numpy  # noqa: F401
        import scipy.linalg  # noqa: F401  (its BLAS loaded too, for the trap)
    elif order != "dropsim":
        raise SystemExit(f"ORDER: expected dropsim or numpy, got {order!r}")
    import dropsim
    from dropsim.campaign import parallel, runner

    if trap:
        sys.path.insert(0, str(HERE))
        import blas_trap

        fly = parallel.fly_drops

        def fly_trapped(*args: object, **kwargs: object) -> None:
            fly(*args, **kwargs)  # type: ignore[arg-type]
            blas_trap.remove()  # the drops are flown: the table's statistics may use BLAS

        parallel.fly_drops = fly_trapped
        print(f"BLAS/LAPACK entry points trapped: {blas_trap.install()}", flush=True)
    with runner.shared_dask_scheduler(backend, None, int(jobs)) as scheduler:  # one cluster
        for name in SCENARIOS:
            scenario = dropsim.load_scenario(HERE.parent / "scenarios" / name)
            runner.run_campaign(
                scenario,
                n_drops=int(n_drops),
                root_seed=scenario.campaign.root_seed,
                jobs=int(jobs),
                backend=backend,
                scheduler=scheduler,
                out_dir=Path(out) / Path(name).stem,
            )


if __name__ == "__main__":
    main()
