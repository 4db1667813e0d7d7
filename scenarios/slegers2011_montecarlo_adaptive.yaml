# dropsim's adaptive variant of the section 6 Monte Carlo (Slegers & Yakimenko 2011, Fig. 9).
#
# Identical to slegers2011_montecarlo.yaml (the paper's system as printed) except for four
# guidance options that go beyond the paper:
#   frame: estimated_wind      the box, homing, final turn and approach are laid out along the
#                              wind the navigation has estimated, not the assumed prevailing
#                              heading (the true heading is dispersed by 15 deg 1-sigma);
#   air_data_after_tip: estimate   the wind fit keeps running through the final turn and
#                              approach, so the turn updates see the ground-wind ramp (WF);
#   strong_wind_approach: backing  in a wind above the airspeed, a parafoil that has drifted
#                              to its TIP facing the wind backs in to the target without a turn;
#   unreachable_target: min_miss   once the estimated wind puts the target out of reach, fly
#                              the heading that lands closest to it instead of the pattern.
schema_version: 1
name: slegers2011_montecarlo_adaptive
description: Section 6 Monte Carlo flown with dropsim's adaptive guidance frame and in-turn wind estimation

# Appendix 2 as printed (trims at Vh = 6.63 m/s, Vv = 3.49 m/s, not the quoted 6.82 / 3.05;
# docs/model/plant.md#recalibrated-variant explains keeping it and letting navigation estimate
# Vh and Vv in flight).
parafoil: slegers2011

target: {north_m: 0.0, east_m: 0.0}

# Section 6: nominally 760 m upwind of the target at 700 m; heading at release not stated.
release: {north_m: -760.0, east_m: 0.0, altitude_m: 700.0, heading_deg: 0.0}
start: release

# Section 6 (and the values of Fig. 7 and 8): away 450 m, cycle 125 m, R = 37.5 m, Tapp 7.5 s,
# eta_final 0.95, t1 - texit 3.0 s, tpre 6.0 s, Kturn 1.0, two updates; N = 25 nodes,
# psidot_max 20 deg/s, k_psi 400. Energy management is flown clockwise.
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
  frame: estimated_wind          # beyond the paper: lay out along the estimated wind
  air_data_after_tip: estimate   # beyond the paper: keep estimating the wind after the TIP
  strong_wind_approach: backing  # beyond the paper: back in when the TIP is behind, W > Vh
  unreachable_target: min_miss   # beyond the paper: out of reach, land as close as possible
  assumed_wind_towards_deg: 0.0   # "assumed by the system to travel down range at 0 deg"
  idvd:
    n_nodes: 25
    psidot_max_degps: 20.0
    k_psi: 400.0

# Section 5: the paper states neither Hp, Q nor R_u; dropsim's defaults (see MpcSettings).
control:
  model: plant            # the MPC's linear model: linearised from this parafoil (eq. 35 form)
  horizon_steps: 10
  tracking_weight: 1.0
  control_weight: 0.02
  brake_limit: 1.0

sensors: table1           # Table 1: bias drawn once per drop, noise on every sample

# Section 6 wind: magnitude W constant down to the TIP, then linear to W + WF at the ground.
# The nominal values below are the means; the per-drop values are drawn in `dispersions`.
wind:
  model: ramp
  speed_mps: 4.75
  towards_deg: 0.0          # direction the air moves TOWARDS (0 = blowing north, down range)
  ground_increment_mps: 0.0
  ramp_top: guidance_tip    # the paper's reading: the ramp starts at this drop's TIP, so the
  ramp_top_altitude_m: null # truth depends on the law (scenarios/slegers2011_sweep.yaml: fixed)

# What the flight software believes at release, before navigation has estimated anything.
prior:
  # The forecast: the mean wind blowing down range (the paper gives only the assumed heading).
  wind: {speed_mps: 4.75, towards_deg: 0.0}
  airspeed_h_mps: null      # null: the parafoil's trim glide (a calibration from earlier flights)
  sink_rate_mps: null

dispersions:
  release:                  # offsets added to the nominal release point; 50 m 1-sigma each
    north_offset_m: {distribution: normal, mean: 0.0, std: 50.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 50.0}
    altitude_offset_m: {distribution: normal, mean: 0.0, std: 50.0}
  wind:                     # the true wind of each drop (values, not offsets)
    speed_mps: {distribution: normal, mean: 4.75, std: 2.0}            # W
    towards_deg: {distribution: normal, mean: 0.0, std: 15.0}          # true direction (towards)
    ground_increment_mps: {distribution: normal, mean: 0.0, std: 1.5}  # WF

campaign:
  drops: 100
  seed: 20110336            # fixed: a campaign is reproducible bit for bit

# Section 6: 6-DoF integrated with fourth-order Runge-Kutta at 0.05 s; MPC sample time 0.5 s.
simulation:
  dt_s: 0.05
  control_period_s: 0.5
  max_time_s: 1200.0
