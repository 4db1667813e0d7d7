# The paper's section 6 Monte Carlo (slegers2011_montecarlo.yaml) with a truth that does not
# depend on the guidance law, for sweeps and comparisons of laws (docs/model/guidance-laws.md).
#
# The only change is the ground-wind ramp's top. The paper's wind is "magnitude W until the
# TIP", then linear to W + WF at the ground; read literally the ramp starts where each drop's
# guidance reports its turn initiation point, so a law with another TIP (or none, like the
# spiral) would meet another wind. Here the ramp starts at a fixed 93 m: the TIP altitude of
# the paper's own terminal runs (Fig. 7 and 8, from z = -93 m), which is also the typical TIP
# of the paper campaign flown with the paper's reading (median 94.2 m over its 100 drops in
# results/slegers2011_montecarlo/, mean 88.5 m). Every drop id keeps the sampled inputs of the
# paper campaign (same seed and streams); W, WF and the release are dispersed as there.
#
# guidance.law selects the law (slegers2011, constant_rate_turn, spiral); each law reads its
# own keys, so another law needs its own guidance section (the keys below are slegers2011's).
schema_version: 1
name: slegers2011_sweep
description: Section 6 Monte Carlo with the ground-wind ramp from a fixed 93 m (a truth independent of the law)

# Appendix 2 as printed (trims at Vh = 6.63 m/s, Vv = 3.49 m/s, not the quoted 6.82 / 3.05;
# navigation estimates Vh and Vv in flight).
parafoil: slegers2011

target: {north_m: 0.0, east_m: 0.0}

# Section 6: nominally 760 m upwind of the target at 700 m; heading at release not stated.
release: {north_m: -760.0, east_m: 0.0, altitude_m: 700.0, heading_deg: 0.0}
start: release

# Section 6 (and the values of Fig. 7 and 8): away 450 m, cycle 125 m, R = 37.5 m, Tapp 7.5 s,
# eta_final 0.95, t1 - texit 3.0 s, tpre 6.0 s, Kturn 1.0, two updates; N = 25 nodes,
# psidot_max 20 deg/s, k_psi 400. Energy management is flown clockwise.
guidance:
  law: slegers2011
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

# Section 6 wind: magnitude W constant down to 93 m (see above), then linear to W + WF at the ground.
# The nominal values below are the means; the per-drop values are drawn in `dispersions`.
wind:
  model: ramp
  speed_mps: 4.75
  towards_deg: 0.0          # direction the air moves TOWARDS (0 = blowing north, down range)
  ground_increment_mps: 0.0
  ramp_top: altitude        # the same for every law (not the paper's reading, guidance_tip)
  ramp_top_altitude_m: 93.0 # the TIP altitude of Fig. 7 and 8, the campaign's median TIP

# What the flight software believes at release, before navigation has estimated anything.
prior:
  # The forecast: the nominal wind (4.75 m/s blowing down range; the paper gives only the
  # assumed heading). "forecast" rather than the numbers, so that a sweep of the wind speed
  # moves the forecast with it.
  wind: forecast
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

# `dropsim sweep scenarios/slegers2011_sweep.yaml` (docs/validation/wind-to-airspeed-sweep.md):
# CEP against the wind-to-airspeed ratio W / Vh from 0 to 1.5 for the paper's law, the two
# baselines it argues against, and the paper's law with dropsim's adaptive options. At each
# point W is fixed (its N(4.75, 2) dispersion removed); WF, the direction, the release and the
# sensors are dispersed as above, with the same draws for every point and law.
sweep:
  vary:
    wind_to_airspeed_ratio: "0:1.5:11"
  laws:
    slegers2011: {}
    spiral: {}
    constant_rate_turn: {}
    adaptive:                        # as scenarios/slegers2011_montecarlo_adaptive.yaml
      frame: estimated_wind
      air_data_after_tip: estimate
      strong_wind_approach: backing
      unreachable_target: min_miss
  drops: 200
