"""Array layouts shared by the compiled twins of the flight software.

Every twin exchanges plain float64 arrays; these indices are the contract between the
navigation twin (which writes an estimate), the guidance twins (which read it, and write
their output) and the compiled drop (which passes them along).
"""

from __future__ import annotations

# -- the navigation estimate, float64[N_EST] (dropsim.gnc.navigation.Estimate) ---------------
E_TIME = 0  #: time of the measurement [s]
E_N, E_E, E_D = 1, 2, 3  #: position_ned_m
E_VN, E_VE, E_VD = 4, 5, 6  #: velocity_ned_mps
E_PHI, E_THETA, E_PSI = 7, 8, 9  #: euler_rad
E_P, E_Q, E_R = 10, 11, 12  #: rate_body_radps
E_WN, E_WE = 13, 14  #: wind_ned_mps
E_VH = 15  #: airspeed_h_mps
E_VV = 16  #: sink_rate_mps
E_CONV = 17  #: wind_converged (1.0 or 0.0)
N_EST = 18

# -- the target-frame state, float64[N_S] (dropsim.gnc.guidance.base.TargetFrameState) -----
S_TIME, S_X, S_Y, S_Z, S_PSI, S_PSIDOT = 0, 1, 2, 3, 4, 5
S_W, S_WC, S_VH, S_VV, S_CONV = 6, 7, 8, 9, 10
N_S = 11

# -- a law's output, float64[N_OUT] (dropsim.gnc.guidance.base.GuidanceOutput) -------------
O_PHASE = 0  #: Phase.code after the update
O_FRAME = 1  #: frame_heading_rad
O_FREEZE = 2  #: freeze_air_data (1.0 or 0.0)
O_BRAKE = 3  #: brake_command; NaN when the MPC tracks the references
O_N_EVENTS = 4  #: number of rows written in the events array
O_FAIL = 5  #: 0.0, or 1.0 where the Python law would have raised (the drop is re-flown in Python)
N_OUT = 6

#: Rows of the events array, float64[MAX_EVENTS, 2]: (index in dropsim.sim.EVENT_NAMES, time_s).
MAX_EVENTS = 8
#: The event names, in the order of their codes (the same tuple as dropsim.sim.EVENT_NAMES).
EVENT_CODES = ("release", "em_skipped", "unreachable", "em_exit", "tip", "fa_start", "impact")


class TwinUnsupported(Exception):
    """A law, option or input the compiled twins do not cover: the drop flies in Python
    (``engine="auto"``), or ``engine="compiled"`` refuses it with this reason."""
