"""CEP(A) / CEP(B) of two campaigns of the same drops, with its paired bootstrap interval.

The measure of the guidance-defaults work (docs/validation/guidance-defaults.md): fly the
scenario with its derived defaults and with ``dropsim tune``'s values at one fresh root seed,

    dropsim run own_defaults.yaml --drops 1000 --seed 424242 --out A
    dropsim run own_tuned.yaml --drops 1000 --seed 424242 --out B
    python benchmarks/cep_ratio.py A B

and read the ratio and its 95 % interval (the paired bootstrap of ``dropsim tune``'s fresh
check).
"""

from __future__ import annotations

import sys

import pandas as pd

from dropsim.campaign.tune import Objective, fresh_check, misses


def main(a_dir: str, b_dir: str) -> None:
    a, b = (pd.read_parquet(f"{d}/impacts.parquet").sort_values("drop_id") for d in (a_dir, b_dir))
    if not (a.seed.to_numpy() == b.seed.to_numpy()).all():
        raise SystemExit("cep_ratio: the two campaigns do not fly the same drops (seeds differ)")
    fc = fresh_check(Objective(kind="cep"), misses(a), misses(b), int(a.root_seed.iloc[0]))
    print(
        f"{fc.n_drops} paired drops, root seed {fc.root_seed}: "
        f"CEP A {fc.defaults:.2f} m ({fc.defaults_ci[0]:.2f}-{fc.defaults_ci[1]:.2f}), "
        f"B {fc.tuned:.2f} m ({fc.tuned_ci[0]:.2f}-{fc.tuned_ci[1]:.2f}); "
        f"A/B {fc.ratio:.3f} (95 % CI {fc.ratio_ci[0]:.3f} to {fc.ratio_ci[1]:.3f})"
    )


if __name__ == "__main__":
    main(*sys.argv[1:3])
