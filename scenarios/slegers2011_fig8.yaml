# Slegers & Yakimenko (2011), section 6, Fig. 8: terminal guidance from the turn initiation
# point in a constant wind of 7.7 m/s (paper: impact error 0.5 m).
#
# The run starts at the TIP (x0, y0, z0) = (-137, 75, -93) m in the target frame (x down wind,
# y to its right). With the wind blowing towards heading 0 deg (north) the target frame is
# NED: north -137 m, east 75 m (= 2R, the final turn sweeps -2R across the target line), 93 m
# above ground, heading 0 deg = flying down wind (psi0 = 0 at the TIP,
# docs/model/guidance.md#closed-form-terminal-guidance).
# (The paper's text gives this TIP "in Fig. 9", a slip for Fig. 8, whose caption has
# W = -7.7 m/s; eq. (7) puts Dswitch at -139.6 m for that wind.)
schema_version: 1
name: slegers2011_fig8
description: Terminal guidance from the TIP, W = 7.7 m/s, no sensor errors (Fig. 8)

parafoil: slegers2011      # Appendix 2 as printed

target: {north_m: 0.0, east_m: 0.0}
release: {north_m: -137.0, east_m: 75.0, altitude_m: 93.0, heading_deg: 0.0}   # the TIP
start: tip                 # fly the final turn and final approach only

# Section 6 values for Fig. 7 and 8 (the energy-management box is not flown from the TIP).
guidance:
  away_distance_m: 450.0
  cycle_distance_m: 125.0
  turn_radius_m: 37.5
  approach_time_s: 7.5
  fa_efficiency: 0.95
  exit_lead_s: 3.0
  entry_lead_time_s: 6.0
  entry_lead_gain: 1.0
  n_updates: 2
  assumed_wind_towards_deg: 0.0
  idvd: {n_nodes: 25, psidot_max_degps: 20.0, k_psi: 400.0}

control: {model: plant}

sensors: none              # the single runs of Fig. 7 and 8 show no sensor errors

# Constant wind (no ramp: ground increment 0), blowing towards heading 0 deg.
wind: {model: ramp, speed_mps: 7.7, towards_deg: 0.0, ground_increment_mps: 0.0}

# The wind estimate made during energy management is taken as exact; Vh and Vv: the trim glide.
prior: {wind: true_wind, airspeed_h_mps: null, sink_rate_mps: null}

campaign: {drops: 1, seed: 8}   # nothing is random here; the seed only fixes the format

simulation: {dt_s: 0.05, control_period_s: 0.5, max_time_s: 300.0}
