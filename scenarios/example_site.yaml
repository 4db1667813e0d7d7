# Your own drop zone: a geodetic target, a release 3 km upwind at 1500 m above the ground,
# a sounding file with its forecast uncertainty, and the 1976 standard atmosphere.
# Illustrative: the site, the sounding and the uncertainties are made up for the example
# (docs/guide/your-own-drop-zone.md walks through every key).
schema_version: 1
name: example_site
description: Example drop zone (geodetic target, sounding with uncertainty, ISA)

parafoil: slegers2011

# The NED origin: WGS84 latitude/longitude, ground elevation above mean sea level.
site: {latitude_deg: 47.0, longitude_deg: 8.0, elevation_m: 420.0}

# The target 1200 m north and 300 m west of the site, given geodetically; the ground is a
# flat plane at the site's elevation.
target: {latitude_deg: 47.0107934, longitude_deg: 7.9960550}

# Released 3 km from the target on bearing 275 deg (clockwise from true north, from the
# target to the release): upwind of a wind from about 275 deg. Altitude above the ground.
release: {bearing_deg: 275.0, range_m: 3000.0, altitude_agl_m: 1500.0, heading_deg: 95.0}

atmosphere: {model: isa, temperature_offset_K: 0.0}

# The flight software's prior and assumed wind: the forecast at the release (4.5 m/s from
# 287 deg, rounded as a crew would brief it).
guidance: {assumed_wind_towards_deg: 107.0}   # towards = from 287 deg + 180
prior: {wind: {speed_mps: 4.5, towards_deg: 107.0}}

sensors: table1

# The forecast: a sounding file (altitudes above sea level, knots, direction FROM). The flight
# software is told this profile; each drop's true wind is drawn around it (dispersions.forecast).
wind:
  model: profile
  file: soundings/example_site.csv

dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 50.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 50.0}
    altitude_offset_m: {distribution: normal, mean: 0.0, std: 50.0}
  forecast:
    speed_scale: {distribution: normal, mean: 1.0, std: 0.15}      # the whole profile x factor
    rotation_deg: {distribution: normal, mean: 0.0, std: 15.0}     # clockwise, every level
    error_profile: {distribution: gauss_markov, std: 1.0, correlation_length_m: 300.0}

campaign:
  drops: 1000
  seed: 20261216
