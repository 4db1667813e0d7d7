# The paper's Monte Carlo (slegers2011_montecarlo.yaml) flown through continuous turbulence:
# everything else is the paper's section 6 case, so the difference between the two campaigns
# is what gusts cost. The paper's own runs had no turbulence.
#
# Gusts: the low-altitude Dryden model of MIL-F-8785C / MIL-HDBK-1797, horizontal components,
# one realisation per drop from its own random stream. "surface_wind" sets the handbook's W20
# (the wind at 20 ft) to each drop's own dispersed surface wind W + WF: at the mean 4.75 m/s
# that is 0.93 m/s RMS per component near the ground and 0.48 m/s from 1000 ft (305 m) up.
# "light" instead fixes W20 = 15 kt (7.7 m/s) for every drop.
schema_version: 1
name: slegers2011_montecarlo_gusts
description: Section 6 Monte Carlo (Fig. 9) in Dryden turbulence at each drop's surface wind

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
  gusts: {model: dryden, intensity: surface_wind}   # or light, moderate, severe; or w20_mps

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
