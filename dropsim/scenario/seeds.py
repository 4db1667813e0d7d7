"""How a drop's random numbers are seeded, and the bounds of a root seed and a drop count.

The drop's seed sequence is ``SeedSequence(root_seed, spawn_key=(drop_index,))``. Inside a
drop every named stream has its own child with a fixed stream index (:data:`STREAMS`)::

    SeedSequence(root_seed, spawn_key=(drop_index, k))

which is exactly the k-th child that ``SeedSequence(root_seed, spawn_key=(drop_index,))``
spawns. The scalar dispersions go one level further, one grandchild per quantity
(``spawn_key=(drop_index, k, j)``, ``stream`` and ``index`` of the registry
:data:`~dropsim.scenario.dispersions.DISPERSED`), so that changing the distribution of one
quantity (a ``Fixed`` that draws nothing becoming a ``Normal``) leaves the draws of every
other quantity unchanged. Adding a stream or a quantity at a new index never reshuffles the
existing ones.

The root seed's bound :data:`MAX_ROOT_SEED` and the drop count's :data:`MAX_DROPS` are
defined here only; every check of a seed or a count (the scenario, the campaign runner,
tune and the command line) reads them.

References
----------
Scientific Python SPEC 7 (``SeedSequence`` spawning).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from dropsim.errors import ParameterError

__all__ = [
    "MAX_DROPS",
    "MAX_ROOT_SEED",
    "MAX_ROOT_SEED_TEXT",
    "STREAMS",
    "check_drop_index",
    "check_n_drops",
    "check_root_seed",
    "quantity_rng",
    "seed_text",
    "stream_seed",
]

#: Fixed stream index of every named per-drop random stream (the second spawn-key entry).
STREAMS: Mapping[str, int] = {
    "release": 0,
    "wind": 1,
    "sensor_biases": 2,
    "sensor_noise": 3,
    "gusts": 4,
    "vehicle": 5,
    "forecast": 6,
}
#: Most drops in one campaign (documented in docs/reference/exit-codes.md#input-limits).
MAX_DROPS = 10**8
#: Largest root seed accepted: seeds are stored in a signed 64-bit column of the results.
MAX_ROOT_SEED = 2**63 - 1
#: :data:`MAX_ROOT_SEED` as the messages write it.
MAX_ROOT_SEED_TEXT = "2**63 - 1"


def _short_int(n: object) -> str:
    """An integer for a message: in full up to 20 digits, else its digit count."""
    if isinstance(n, int | np.integer) and not isinstance(n, bool) and abs(int(n)) >= 10**20:
        return f"an integer of about {int((int(n).bit_length() - 1) * math.log10(2)) + 1} digits"
    return repr(n)


def check_n_drops(n_drops: int) -> int:
    """``n_drops`` as an ``int`` if it is a count of drops, 1 to :data:`MAX_DROPS`."""
    n = n_drops
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 1 <= n <= MAX_DROPS:
        raise ParameterError(
            "n_drops", f"expected an integer 1 to {MAX_DROPS} (10^8), got {_short_int(n)}"
        )
    return int(n)


def check_root_seed(seed: int) -> int:
    """``seed`` as an ``int`` if it is a root seed, 0 to :data:`MAX_ROOT_SEED`."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ParameterError("root_seed", f"expected an integer, got {seed!r}")
    if not 0 <= seed <= MAX_ROOT_SEED:
        raise ParameterError(
            "root_seed", f"expected 0 <= seed <= {MAX_ROOT_SEED_TEXT}, got {_short_int(seed)}"
        )
    return int(seed)


def check_drop_index(drop_index: int) -> int:
    """``drop_index`` as an ``int`` if it is a drop's index (>= 0)."""
    if isinstance(drop_index, bool) or not isinstance(drop_index, int | np.integer):
        raise ParameterError("drop_index", f"expected an integer, got {drop_index!r}")
    if drop_index < 0:
        raise ParameterError("drop_index", f"expected >= 0, got {_short_int(drop_index)}")
    return int(drop_index)


def stream_seed(root_seed: int, drop_index: int, stream: str) -> np.random.SeedSequence:
    """Seed sequence of one named stream of one drop.

    Parameters
    ----------
    root_seed : int
        Campaign root seed.
    drop_index : int
        Index of the drop (>= 0).
    stream : str
        A name of :data:`STREAMS`.

    Returns
    -------
    numpy.random.SeedSequence
        ``SeedSequence(root_seed, spawn_key=(drop_index, STREAMS[stream]))``, the same as the
        corresponding child spawned by the drop's ``SeedSequence(root_seed,
        spawn_key=(drop_index,))``.
    """
    try:
        k = STREAMS[stream]
    except KeyError:
        valid = ", ".join(STREAMS)
        raise ValueError(f"unknown stream {stream!r} (expected one of: {valid})") from None
    seed = check_root_seed(root_seed)
    index = check_drop_index(drop_index)
    return np.random.SeedSequence(seed, spawn_key=(index, k))


def seed_text(root_seed: int, drop_index: int) -> str:
    """The description of a drop's seed sequence written in its ``seed`` column."""
    return f"SeedSequence({root_seed}, spawn_key=({drop_index},))"


def quantity_rng(
    root_seed: int, drop_index: int, stream: str, quantity: int
) -> np.random.Generator:
    """The generator of one dispersed quantity of one drop: the ``quantity``-th grandchild of
    the drop's ``stream``."""
    ss = np.random.SeedSequence(root_seed, spawn_key=(drop_index, STREAMS[stream], quantity))
    return np.random.default_rng(ss)
