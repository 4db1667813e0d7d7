# A Monte Carlo campaign of the paper's precision-placement strategy flown by a published
# 148 kg paraglider (vehicles/toglia2010_paraglider.yaml) instead of the paper's 2.3 kg system.
#
# The guidance geometry (turn radius, approach time, energy-management box) is left out on
# purpose: dropsim derives it from this vehicle's own turn and glide and the release altitude
# and prints what it chose (docs/reference/vehicle.md#guidance-values-from-the-vehicle). The
# MPC's roll/yaw model is linearised from this vehicle. Dispersions and sensor errors are the
# paper's section 6 and Table 1.
schema_version: 1
name: toglia2010_paraglider_montecarlo
description: Paper strategy and dispersions flown by the Toglia & Vendittelli (2010) paraglider

parafoil: ../vehicles/toglia2010_paraglider.yaml

target: {north_m: 0.0, east_m: 0.0}
# 1000 m up and 2 km upwind: the glide (ratio 3.9) reaches the target from about 3.9 km.
release: {north_m: -2000.0, east_m: 0.0, altitude_m: 1000.0, heading_deg: 0.0}
start: release

guidance:
  assumed_wind_towards_deg: 0.0
  idvd:
    n_nodes: 25
    psidot_max_degps: 8.0   # ~0.7 of this vehicle's 11 deg/s full-brake turn (dropsim trim)
    k_psi: 400.0

control: {model: plant}

sensors: table1

wind:
  model: ramp
  speed_mps: 4.75
  towards_deg: 0.0          # direction the air moves TOWARDS (0 = blowing north, down range)
  ground_increment_mps: 0.0
  ramp_top_altitude_m: null

prior:
  wind: {speed_mps: 4.75, towards_deg: 0.0}
  airspeed_h_mps: null
  sink_rate_mps: null

dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 50.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 50.0}
    altitude_offset_m: {distribution: normal, mean: 0.0, std: 50.0}
  wind:
    speed_mps: {distribution: normal, mean: 4.75, std: 2.0}
    towards_deg: {distribution: normal, mean: 0.0, std: 15.0}
    ground_increment_mps: {distribution: normal, mean: 0.0, std: 1.5}

campaign:
  drops: 100
  seed: 20101005

simulation:
  dt_s: 0.05
  control_period_s: 0.5
  max_time_s: 1200.0
