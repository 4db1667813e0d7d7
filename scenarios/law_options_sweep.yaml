# The law options beyond the paper (final_turn_side, drift_model) against the wind-to-airspeed
# ratio, on the own drop (scenarios/own_drop_1500m.yaml: 1500 m above the ground, 3 km upwind,
# a sheared, veering sounding of 3 m/s from 250 deg at the ground to 9 m/s from 290 deg at the
# release, the 2.99 kg canopy), flown with the paper's guidance values, written out here.
#
# The sweep scales the truth's sounding: it fixes forecast.speed_scale (the whole profile
# times a factor; its 0.15 spread is removed, as the paper's sweep removes the spread of W) at
# each point; the forecast the flight software is told stays the sounding below, so the stronger and weaker winds are forecast errors that the
# navigation's estimate has to find (the forecast drift model scales the forecast's shape by
# it). The ratio W / Vh of each drop is the impacts table's wind_to_airspeed_ratio (the
# sounding's strongest wind over the trim airspeed, 7.55 m/s): 1.19 times the scale.
# See docs/validation/law-options-sweep.md.
schema_version: 1
name: law_options_sweep
description: Own drop, the paper's guidance values; the law options against the wind's scale

# The own drop's 2.99 kg canopy, its inertia scaled with the mass (x 1.3, the same shape; the
# own drop keeps the 2.3 kg base's inertia, which the plausibility check warns about).
parafoil:
  base: slegers2011
  mass_kg: 2.99
  Ixx_kgm2: 0.5499
  Iyy_kgm2: 0.5213
  Izz_kgm2: 0.0676
  Ixz_kgm2: 0.0351

site: {latitude_deg: 47.0, longitude_deg: 8.0, elevation_m: 420.0}
target: {north_m: 0.0, east_m: 0.0}

release: {bearing_deg: 275.0, range_m: 3000.0, altitude_agl_m: 1500.0, heading_deg: 95.0}

atmosphere: {model: isa, temperature_offset_K: 0.0}

# The paper's section 6 values (the derived defaults would change with the vehicle and the
# release); the assumed and prior winds are the defaults: the mean wind below the release.
guidance:
  away_distance_m: 450.0
  cycle_distance_m: 125.0
  turn_radius_m: 37.5
  approach_time_s: 7.5

sensors: {preset: table1, gps_bias_m: 3.0}

wind:
  model: profile
  table:
    - {altitude_m: 0.0, speed_mps: 3.0, from_deg: 250.0}
    - {altitude_m: 300.0, speed_mps: 4.5, from_deg: 260.0}
    - {altitude_m: 600.0, speed_mps: 6.0, from_deg: 270.0}
    - {altitude_m: 900.0, speed_mps: 7.0, from_deg: 275.0}
    - {altitude_m: 1200.0, speed_mps: 8.0, from_deg: 285.0}
    - {altitude_m: 1500.0, speed_mps: 9.0, from_deg: 290.0}

dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 50.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 50.0}
    altitude_offset_m: {distribution: normal, mean: 0.0, std: 30.0}
  forecast:
    speed_scale: {distribution: normal, mean: 1.0, std: 0.15}
    rotation_deg: {distribution: normal, mean: 0.0, std: 15.0}

campaign:
  drops: 300
  seed: 20261224

sweep:
  vary:
    dispersions.forecast.speed_scale: [0.2, 0.4, 0.6, 0.8, 1.0, 1.2]
  laws:
    slegers2011: {}
    best_side: {final_turn_side: best}
    forecast_drift: {drift_model: forecast}
    both: {final_turn_side: best, drift_model: forecast}
  drops: 100
