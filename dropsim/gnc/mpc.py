"""Model predictive yaw tracking on a linear roll/yaw model (eq. 35-40).

The controller follows a heading (yaw) reference with the normalised asymmetric brake
``delta_a / d`` (positive turns right, saturated at ``brake_limit``). It predicts the heading
over ``horizon_steps`` samples with a discrete linear model of the state
``x = [phi, psi, p, r]`` (roll [rad], yaw [rad], roll rate [rad/s], yaw rate [rad/s]) and
minimises the quadratic cost of eq. 39. The model is time-invariant, so the unconstrained
minimiser (eq. 40) is a constant matrix: it is computed once, and each sample applies only the
first row of it, which costs two short dot products.

This is flight software: it knows only its own linear model, never the truth plant. The closed
loop passes in a model linearised from the plant (``RollYawModel(Ad=..., Bd=...)``), or the
paper's eq. 35 rescaled to the brake unit used here (:meth:`RollYawModel.paper_eq35`).

References
----------
Slegers & Yakimenko (2011), section 5, eq. 35-40. ``docs/model/mpc.md#roll-yaw-model`` and
``docs/model/plant.md#linearisation`` (the 0.221 scaling of B).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dropsim import _fixed_order
from dropsim.errors import ParameterError

FloatArray = NDArray[np.float64]

#: Number of states of the roll/yaw model, ``[phi, psi, p, r]``.
N_ROLL_YAW_STATES = 4
#: Index of the yaw angle in the roll/yaw state; the output matrix is ``C = e_psi^T``.
IX_PSI = 1

_TWO_PI = 2.0 * math.pi

#: Discrete A of eq. 35 (T = 0.5 s), state [phi, psi, p, r].
_PAPER_A = (
    (0.962, 0.0, 0.153, 0.012),
    (0.0078, 1.0, -0.011, 0.043),
    (-0.103, 0.0, 0.033, 0.004),
    (0.0191, 0.0, -0.0023, -0.003),
)
#: Discrete B of eq. 35 in the paper's (unstated) brake unit.
_PAPER_B = (-0.006, 0.0501, -0.0131, 0.1098)
#: Least-squares ratio Bd(paper) / Bd(model per unit delta_a / d),
#: docs/model/plant.md#linearisation.
PAPER_B_SCALE = 0.221
#: Sample time of eq. 35 [s].
PAPER_SAMPLE_TIME_S = 0.5


def _readonly(array: ArrayLike) -> FloatArray:
    out = np.array(array, dtype=np.float64)
    out.flags.writeable = False
    return out


@numba.njit(cache=True, fastmath=False)
def _command_kernel(
    g: FloatArray, psi_ref: FloatArray, h: FloatArray, x: FloatArray
) -> float:  # pragma: no cover - compiled
    """``g . psi_ref - h . x``, each product summed from the first element on (a BLAS dot
    product's order and fused multiply-adds vary with the CPU)."""
    gr = 0.0
    for i in range(g.shape[0]):
        gr += g[i] * psi_ref[i]
    hx = 0.0
    for i in range(h.shape[0]):
        hx += h[i] * x[i]
    return gr - hx


#: Longest prediction horizon accepted [samples]: 100 s at the paper's 0.5 s, far beyond a
#: final turn; the prediction matrices grow as its square.
MAX_HORIZON_STEPS = 200


@dataclass(frozen=True, kw_only=True)
class MpcSettings:
    """Weights, horizon and saturation of the yaw-tracking MPC.

    Parameters
    ----------
    horizon_steps : int
        Prediction horizon Hp [samples]; with the 0.5 s sample time the default of 10 looks
        5 s ahead, about a quarter of the paper's 17 s final turn.
    tracking_weight : float
        q in Q = q I, weight on the squared heading error [1/rad^2].
    control_weight : float
        r in R_u = r I, weight on the squared normalised brake [-].
    brake_limit : float
        Saturation of the command, |delta_a / d| <= brake_limit, in (0, 1] [-].

    Notes
    -----
    The paper states neither Hp, Q nor R_u. Only the ratio r / q shapes the gain. The defaults
    (Hp = 10, r / q = 0.02) were chosen on the 6-DoF plant, with the model linearised from it:

    * The brake here is ``delta_a / d``. Per unit of it the model turns about 0.49 rad/s in the
      steady state, so 0.24 rad per sample (``Bd[psi]`` of docs/model/plant.md#linearisation is
      0.226). A weight
      ratio r / q = 0.02 puts the "cost" of full brake equal to a heading error of
      sqrt(0.02) = 0.14 rad (8 deg) held over a sample. So the controller uses most of its
      authority for errors of a few degrees, and less for sub-degree sensor noise.
    * The terminal prototype (docs/model/idvd.md#terminal-phase-prototype): the sluggish Hp = 10,
      R_u = 0.5 Q lagged the final
      turn and missed by 8-10 m, and that R_u = 0.02 Q cut the miss to 4-6 m. The ratio 0.5 is
      the cost of full brake equal to a 40 deg error: the controller then refuses to brake
      hard enough to keep up with a 10-20 deg/s turn.
    * On the plant (truth state fed back), a 90 deg heading step settles within 2 deg in
      3.5 s with 0.25 deg of overshoot; the brake sits at its limit for the first 3 s and then
      comes off smoothly (``tests/test_mpc.py``). A final-turn-like reference (pi in 17.3 s,
      10.4 deg/s, the R = 37.5 m turn) is tracked with a mean lag of 0.2 deg and at most
      1.2 deg at the kinks where the reference starts and stops turning. With r / q = 0.5 the
      mean lag is 1.3 deg and the peak is 6.8 deg.
    * Smaller ratios buy little: r / q = 0.005 takes the peak lag to 0.4 deg. But with 1 deg
      (deg/s) of white noise on phi, psi, p and r, the brake noise grows from 0.077 to 0.10
      (standard deviation, delta_a / d). At r / q = 0.1 it is 0.044, for a peak lag of 3 deg.
    * Hp = 10 (5 s) previews a quarter of the final turn. With r / q = 0.02 the first-row
      gain hardly depends on Hp once Hp >= 5: the heading is an integrator, and the early
      errors dominate the cost. Hp only matters for sluggish weights: at r / q = 0.5 the mean
      ramp lag is 5.5 deg with Hp = 5 and 1.3 deg with Hp = 10.

    References
    ----------
    Slegers & Yakimenko (2011), eq. 39, 40; docs/model/mpc.md#weights;
    docs/model/plant.md#linearisation.
    """

    horizon_steps: int = 10
    tracking_weight: float = 1.0
    control_weight: float = 0.02
    brake_limit: float = 1.0

    def __post_init__(self) -> None:
        hp = self.horizon_steps
        if (
            isinstance(hp, bool)
            or not isinstance(hp, int | np.integer)
            or not 1 <= hp <= MAX_HORIZON_STEPS
        ):
            raise ParameterError(
                "horizon_steps", f"expected an integer 1-{MAX_HORIZON_STEPS} [samples], got {hp!r}"
            )
        object.__setattr__(self, "horizon_steps", int(hp))
        for name, unit in (("tracking_weight", "1/rad^2"), ("control_weight", "-")):
            value = getattr(self, name)
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise ParameterError(name, f"expected a number [{unit}], got {value!r}")
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, f"expected a finite value > 0 [{unit}], got {value!r}")
        lim = self.brake_limit
        if not isinstance(lim, int | float) or isinstance(lim, bool) or not (0.0 < lim <= 1.0):
            raise ParameterError(
                "brake_limit", f"expected 0 < brake_limit <= 1 [delta_a/d], got {lim!r}"
            )


@dataclass(frozen=True, kw_only=True, eq=False)
class RollYawModel:
    """Discrete linear roll/yaw model ``x[k+1] = Ad x[k] + Bd u[k]`` (eq. 35).

    Parameters
    ----------
    Ad : ndarray, shape (4, 4)
        State matrix for ``x = [phi, psi, p, r]`` [rad, rad, rad/s, rad/s].
    Bd : ndarray, shape (4,)
        Input vector per unit of normalised brake ``delta_a / d``.
    sample_time_s : float
        Sample time T of the discretisation [s].

    Notes
    -----
    Stored arrays are read-only float64 copies. Two models are equal when their arrays and
    sample times are.

    References
    ----------
    Slegers & Yakimenko (2011), eq. 35; docs/model/plant.md#linearisation.
    """

    Ad: FloatArray
    Bd: FloatArray
    sample_time_s: float

    def __post_init__(self) -> None:
        ad = np.asarray(self.Ad, dtype=np.float64)
        bd = np.asarray(self.Bd, dtype=np.float64)
        n = N_ROLL_YAW_STATES
        if ad.shape != (n, n):
            raise ParameterError("Ad", f"expected shape ({n}, {n}), got {ad.shape}")
        if bd.shape != (n,):
            raise ParameterError(
                "Bd", f"expected shape ({n},) [per unit delta_a/d], got {bd.shape}"
            )
        if not (np.all(np.isfinite(ad)) and np.all(np.isfinite(bd))):
            raise ValueError("Ad, Bd: expected finite entries")
        t = self.sample_time_s
        if (
            not isinstance(t, int | float)
            or isinstance(t, bool)
            or not (math.isfinite(t) and t > 0.0)
        ):
            raise ParameterError("sample_time_s", f"expected a finite value > 0 [s], got {t!r}")
        object.__setattr__(self, "Ad", _readonly(ad))
        object.__setattr__(self, "Bd", _readonly(bd))
        object.__setattr__(self, "sample_time_s", float(t))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RollYawModel):
            return NotImplemented
        return (
            self.sample_time_s == other.sample_time_s
            and bool(np.array_equal(self.Ad, other.Ad))
            and bool(np.array_equal(self.Bd, other.Bd))
        )

    def __hash__(self) -> int:
        return hash((self.Ad.tobytes(), self.Bd.tobytes(), self.sample_time_s))

    @classmethod
    def paper_eq35(cls) -> RollYawModel:
        """The paper's eq. 35, with its B rescaled to unit ``delta_a / d``.

        Returns
        -------
        RollYawModel
            ``Ad`` as printed in eq. 35; ``Bd = B(eq. 35) / 0.221``; T = 0.5 s.

        Notes
        -----
        The input of eq. 35 is not ``delta_a / d``: linearising the 6-DoF model gives a B
        per unit ``delta_a / d`` that is 1 / 0.221 times the printed one in all four entries
        (docs/model/plant.md#linearisation). Used literally, eq. 35 would make the controller think
        the brake is
        4.5 times weaker than it is.

        References
        ----------
        Slegers & Yakimenko (2011), eq. 35; docs/model/plant.md#linearisation.
        """
        return cls(
            Ad=np.array(_PAPER_A),
            Bd=np.array(_PAPER_B) / PAPER_B_SCALE,
            sample_time_s=PAPER_SAMPLE_TIME_S,
        )


def prediction_matrices(model: RollYawModel, horizon_steps: int) -> tuple[FloatArray, FloatArray]:
    """Heading prediction over the horizon, ``psi_hat = K_CA x_k + K_CAB U`` (eq. 36-38).

    Parameters
    ----------
    model : RollYawModel
        The discrete model; output ``C = [0, 1, 0, 0]`` (the yaw angle).
    horizon_steps : int
        Hp >= 1 [samples].

    Returns
    -------
    K_CA : ndarray, shape (Hp, 4)
        Row i (0-based) is ``C A^(i+1)``: the free response of ``psi[k+i+1]`` to ``x_k``.
    K_CAB : ndarray, shape (Hp, Hp)
        Lower-triangular Toeplitz: entry (i, j) is ``C A^(i-j) B`` for j <= i, else 0; column
        j is the response of the predicted headings to the brake ``u[k+j]``.

    References
    ----------
    Slegers & Yakimenko (2011), eq. 36-38.
    """
    if isinstance(horizon_steps, bool) or not isinstance(horizon_steps, int | np.integer):
        raise ParameterError(
            "horizon_steps", f"expected an integer [samples], got {horizon_steps!r}"
        )
    hp = int(horizon_steps)
    if hp < 1:
        raise ParameterError("horizon_steps", f"expected >= 1 [samples], got {hp}")
    a = model.Ad
    b = model.Bd
    k_ca = np.empty((hp, N_ROLL_YAW_STATES))
    markov = np.empty(hp)  # C A^i B, i = 0 .. Hp-1
    row = a[IX_PSI].copy()  # C A^1
    cab_row = np.zeros(N_ROLL_YAW_STATES)
    cab_row[IX_PSI] = 1.0  # C A^0
    a_t = a.T  # row @ a, as a product summed in a fixed order (dropsim/_fixed_order.py)
    for i in range(hp):
        k_ca[i] = row
        markov[i] = _fixed_order.dot(cab_row.tolist(), b.tolist())
        cab_row = _fixed_order.matvec(a_t, cab_row)
        row = _fixed_order.matvec(a_t, row)
    k_cab = np.zeros((hp, hp))
    for i in range(hp):
        k_cab[i, : i + 1] = markov[i::-1]
    return k_ca, k_cab


class MpcController:
    """Yaw-tracking MPC with the constant gain of eq. 40, computed once.

    Parameters
    ----------
    model : RollYawModel
        Linear roll/yaw model the controller believes in.
    settings : MpcSettings
        Horizon, weights and brake saturation.

    Notes
    -----
    With Q = q I and R_u = r I, eq. 40 reads
    ``U = (K_CAB^T K_CAB + (r/q) I)^-1 K_CAB^T (psi_c - K_CA x_k)``. Only the first element of
    U is applied (receding horizon). Precompute ``g``, the first row of that matrix, and
    ``h = g K_CA``. Then the command is ``u = g . psi_c - h . x_k``, clipped to
    ``+-brake_limit``.

    Heading wrap: a reference that differs from the estimate by a whole turn describes the same
    manoeuvre. The whole reference sequence is shifted by ``2 pi n``, with ``n`` chosen so that
    its first element lies within pi of the estimated yaw. The sequence itself stays continuous
    (it may leave (-pi, pi]). The shift only subtracts ``2 pi n sum(g)``.

    References
    ----------
    Slegers & Yakimenko (2011), eq. 36-40.
    """

    def __init__(self, model: RollYawModel, settings: MpcSettings) -> None:
        self._model = model
        self._settings = settings
        hp = settings.horizon_steps
        k_ca, k_cab = prediction_matrices(model, hp)
        q = settings.tracking_weight
        r = settings.control_weight
        # no BLAS or LAPACK: products and the solve in a fixed order (dropsim/_fixed_order.py)
        hessian = q * _fixed_order.matmul(k_cab.T, k_cab) + r * np.eye(hp)
        full = _fixed_order.solve(hessian, q * k_cab.T)
        self._k_ca = _readonly(k_ca)
        self._k_cab = _readonly(k_cab)
        self._full = _readonly(full)
        # Hot-path constants: u = g . psi_c - h . x - 2 pi n sum(g).
        self._g = _readonly(np.ascontiguousarray(full[0]))
        self._h = _readonly(_fixed_order.matvec(k_ca.T, self._g))
        self._g_sum = _fixed_order.pairwise_sum(self._g)
        self._hp = hp
        self._limit = float(settings.brake_limit)

    @property
    def model(self) -> RollYawModel:
        """The controller's linear model."""
        return self._model

    @property
    def settings(self) -> MpcSettings:
        """Horizon, weights and saturation."""
        return self._settings

    @property
    def horizon_steps(self) -> int:
        """Prediction horizon Hp [samples]; the reference must have this length."""
        return self._hp

    @property
    def sample_time_s(self) -> float:
        """Sample time of the model, and so the spacing of the reference [s]."""
        return self._model.sample_time_s

    @property
    def gain_matrix(self) -> FloatArray:
        """The constant matrix of eq. 40, shape (Hp, Hp), read-only [1/rad]."""
        return self._full

    @property
    def first_row_gain(self) -> FloatArray:
        """First row ``g`` of :attr:`gain_matrix`, shape (Hp,) [1/rad]."""
        return self._g

    @property
    def state_gain(self) -> FloatArray:
        """``h = g K_CA``, shape (4,), so that ``u = g . psi_c - h . x`` [per unit of x]."""
        return self._h

    @property
    def prediction(self) -> tuple[FloatArray, FloatArray]:
        """``(K_CA, K_CAB)`` of eq. 37-38, read-only."""
        return self._k_ca, self._k_cab

    @staticmethod
    def _shift(psi_est: float, psi_ref0: float) -> float:
        """Whole turns to subtract from the reference so that its first element lies in
        (psi_est - pi, psi_est + pi] [rad]."""
        d = psi_ref0 - psi_est
        if -math.pi < d <= math.pi:
            return 0.0
        return _TWO_PI * math.ceil((d - math.pi) / _TWO_PI)

    def _check(self, state_est: FloatArray, psi_ref_rad: FloatArray) -> None:
        if state_est.shape != (N_ROLL_YAW_STATES,):
            raise ParameterError(
                "state_est", f"expected shape (4,) [phi, psi, p, r], got {state_est.shape}"
            )
        if psi_ref_rad.shape != (self._hp,):
            raise ParameterError(
                "psi_ref_rad", f"expected shape ({self._hp},) [rad], got {psi_ref_rad.shape}"
            )

    def optimal_sequence(self, state_est: FloatArray, psi_ref_rad: FloatArray) -> FloatArray:
        """The whole unconstrained minimiser U of eq. 40, heading wrap applied.

        Parameters
        ----------
        state_est : ndarray, shape (4,)
            Estimated ``[phi, psi, p, r]`` [rad, rad, rad/s, rad/s].
        psi_ref_rad : ndarray, shape (Hp,)
            Reference headings for samples k+1 ... k+Hp, NED, clockwise from north [rad].

        Returns
        -------
        ndarray, shape (Hp,)
            Brakes ``u[k] ... u[k+Hp-1]`` [delta_a/d], not saturated.
        """
        x = np.asarray(state_est, dtype=np.float64)
        ref = np.asarray(psi_ref_rad, dtype=np.float64)
        self._check(x, ref)
        shift = self._shift(float(x[IX_PSI]), float(ref[0]))
        free = _fixed_order.matvec(self._k_ca, x)
        return _fixed_order.matvec(self._full, ref - shift - free)

    def brake_command(self, state_est: FloatArray, psi_ref_rad: FloatArray) -> float:
        """Brake command for this sample: first element of eq. 40, saturated.

        Parameters
        ----------
        state_est : ndarray, shape (4,)
            Estimated ``[phi, psi, p, r]`` [rad, rad, rad/s, rad/s]; psi may be wrapped.
        psi_ref_rad : ndarray, shape (Hp,)
            Reference headings for samples k+1 ... k+Hp [rad], a continuous (unwrapped)
            sequence. It is shifted by a whole number of turns so that its first element lies
            within pi of the estimated psi.

        Returns
        -------
        float
            ``delta_a / d`` in ``[-brake_limit, brake_limit]``; positive turns right.

        Raises
        ------
        ValueError
            On wrong shapes or a non-finite result (a NaN estimate must not turn into a
            silent full brake).
        """
        if state_est.shape != (N_ROLL_YAW_STATES,) or psi_ref_rad.shape != (self._hp,):
            self._check(np.asarray(state_est), np.asarray(psi_ref_rad))
        u = _command_kernel(self._g, psi_ref_rad, self._h, state_est)
        if not math.isfinite(u):
            raise ValueError("brake_command: non-finite command (estimate or reference not finite)")
        psi_est = float(state_est[IX_PSI])
        d = float(psi_ref_rad[0]) - psi_est
        if not -math.pi < d <= math.pi:
            u -= self._g_sum * self._shift(psi_est, float(psi_ref_rad[0]))
        lim = self._limit
        if u > lim:
            return lim
        if u < -lim:
            return -lim
        return u
