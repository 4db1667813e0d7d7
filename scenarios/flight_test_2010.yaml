# Slegers & Yakimenko (2011), section 7 and Fig. 10: the flight test of the 2.3 kg parafoil of
# Appendix 2 (paper: impact 7.4 m from the target, 146 s after release), as a replay case.
#
# Reading of the range axes. The paper does not define "down range" and "cross range". Its
# section 6 says the prevailing wind is assumed "to travel down range at a heading of zero
# degrees", i.e. down range is the heading-0 axis, north, and cross range is then east (to
# its right). We read section 7 in the same frame: released at north +330 m, east -240 m.
# That point lies 408 m from the target on bearing 324 deg, 14 deg off the upwind line of a
# wind from 310 deg: an upwind release, as in section 6 (760 m upwind at 700 m).
# The other reading, down range along the wind (towards 130 deg), would put the release 330 m
# DOWNWIND of the target; with wind-to-airspeed ratios of 0.70-0.98 the parafoil could then
# not have penetrated back upwind to leave energy management after 97 s and home to 60 m
# upwind of the target by 121 s, as reported. So: NED, down range = north, cross range = east.
schema_version: 1
name: flight_test_2010
description: Section 7 flight test (Fig. 10), wind from 310 deg at 4.9-6.7 m/s

parafoil: slegers2011      # Appendix 2, the system flown in section 7

target: {north_m: 0.0, east_m: 0.0}
# Section 7: 330 m down range, -240 m cross range, 610 m above ground. Heading not stated.
release: {north_m: 330.0, east_m: -240.0, altitude_m: 610.0, heading_deg: 0.0}
start: release

# Section 7: away 200 m, cycle 120 m, R = 30 m. Not stated for the test: Tapp, eta_final,
# t1 - texit, tpre, Kturn, the updates and the IDVD settings; the section 6 values are used.
guidance:
  away_distance_m: 200.0
  cycle_distance_m: 120.0
  turn_radius_m: 30.0
  approach_time_s: 7.5
  fa_efficiency: 0.95
  exit_lead_s: 3.0
  entry_lead_time_s: 6.0
  entry_lead_gain: 1.0
  n_updates: 2
  # Wind from 310 deg blows towards 130 deg: the target frame's x axis (down wind).
  assumed_wind_towards_deg: 130.0
  idvd: {n_nodes: 25, psidot_max_degps: 20.0, k_psi: 400.0}

control: {model: plant}

sensors: table1            # the paper gives no error budget for the test article

# "Wind was from 310 deg with magnitude varying from 4.9 to 6.7 m/s" (wind-to-airspeed ratio
# 0.70-0.98). No profile was published; assumed: 6.7 m/s at the release altitude decreasing
# linearly to 4.9 m/s at the ground, direction constant. Meteorological convention: from_deg
# is the direction the wind blows FROM, clockwise from north.
wind:
  model: profile
  table:
    - {altitude_m: 0.0, speed_mps: 4.9, from_deg: 310.0}
    - {altitude_m: 610.0, speed_mps: 6.7, from_deg: 310.0}

# What the flight software believes at release: the wind the team reported aloft, 6.7 m/s
# from 310 deg, i.e. towards 130 deg; Vh and Vv of the trim glide.
prior:
  wind: {speed_mps: 6.7, towards_deg: 130.0}
  airspeed_h_mps: null
  sink_rate_mps: null

# A replay: no release or wind dispersion; each drop differs only by its sensor errors.
campaign: {drops: 100, seed: 2010}

simulation: {dt_s: 0.05, control_period_s: 0.5, max_time_s: 1200.0}
