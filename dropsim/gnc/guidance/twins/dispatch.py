"""The compiled guidance laws by code: which twin flies a law (:func:`twin_for`) and one
update of it (:func:`law_update`), for the compiled drop (:mod:`dropsim.drop_kernel`).

Only the built-in laws have twins, and only their exact classes: a subclass or any other
class is a plug-in law and flies in Python (:class:`~.layout.TwinUnsupported`).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.base import GuidanceContext
from dropsim.gnc.guidance.constant_rate_turn import ConstantRateTurn
from dropsim.gnc.guidance.slegers2011 import Slegers2011
from dropsim.gnc.guidance.spiral import Spiral
from dropsim.gnc.guidance.twins import pattern, spiral, unguided
from dropsim.gnc.guidance.twins.layout import TwinUnsupported
from dropsim.gnc.guidance.unguided import Unguided

FloatArray = NDArray[np.float64]

#: The laws' codes.
CODE_SLEGERS2011, CODE_CONSTANT_RATE_TURN, CODE_SPIRAL, CODE_UNGUIDED = 0, 1, 2, 3


def twin_for(
    law_cls: type, params: Any, context: GuidanceContext
) -> tuple[int, FloatArray, FloatArray]:
    """(code, parameters, initial memory) of the twin of ``law_cls(params, context)``.

    Raises
    ------
    TwinUnsupported
        ``law_cls`` is not a built-in law, or the twin does not cover an option of
        ``params`` (the reason says which).
    """
    if law_cls is Slegers2011:
        return (CODE_SLEGERS2011, *pattern.pack(law_cls, params, context))
    if law_cls is ConstantRateTurn:
        return (CODE_CONSTANT_RATE_TURN, *pattern.pack(law_cls, params, context))
    if law_cls is Spiral:
        return (CODE_SPIRAL, *spiral.pack(params, context))
    if law_cls is Unguided:
        return (CODE_UNGUIDED, *unguided.pack(params, context))
    raise TwinUnsupported(f"{law_cls.__name__} is a plug-in law: no compiled twin")


@numba.njit(cache=True, fastmath=False)
def law_update(
    code: int,
    lp: FloatArray,
    lm: FloatArray,
    est: FloatArray,
    refs_out: FloatArray,
    out: FloatArray,
    events: FloatArray,
) -> None:  # pragma: no cover - compiled
    """One update of the law ``code`` (see the laws' ``update``)."""
    if code == CODE_SLEGERS2011 or code == CODE_CONSTANT_RATE_TURN:
        pattern.update(lp, lm, est, refs_out, out, events)
    elif code == CODE_SPIRAL:
        spiral.update(lp, lm, est, refs_out, out, events)
    else:
        unguided.update(lp, lm, est, refs_out, out, events)
