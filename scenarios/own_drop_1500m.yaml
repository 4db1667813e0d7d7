# A new user's own drop, unlike the paper's: 1500 m above the ground, released 3 km upwind on
# bearing 275 deg, a 2.99 kg version of the paper's canopy, a sheared and veering sounding
# (250-290 deg, 3-9 m/s) and no `guidance` section, so every guidance value is derived.
# Illustrative: the site is example_site.yaml's; the sounding and the uncertainties are made up.
# The "Guidance defaults", "Planning search" and "Law options" work measures on this drop.
schema_version: 1
name: own_drop_1500m
description: Own drop, 1500 m AGL, 3 km upwind, sheared sounding, 2.99 kg canopy, derived guidance

# 1.3 times the paper's 2.3 kg, its inertia scaled with the mass (a heavier payload in the same
# geometry: the base's 0.423, 0.401, 0.052, 0.027 kg m^2 times 1.3).
parafoil: {base: slegers2011, mass_kg: 2.99, Ixx_kgm2: 0.5499, Iyy_kgm2: 0.5213, Izz_kgm2: 0.0676,
           Ixz_kgm2: 0.0351}

site: {latitude_deg: 47.0, longitude_deg: 8.0, elevation_m: 420.0}
target: {north_m: 0.0, east_m: 0.0}

# Bearing clockwise from true north, from the target to the release: upwind of the ~275 deg wind.
release: {bearing_deg: 275.0, range_m: 3000.0, altitude_agl_m: 1500.0, heading_deg: 95.0}

atmosphere: {model: isa, temperature_offset_K: 0.0}

sensors: {preset: table1, gps_bias_m: 3.0}

# The forecast sounding, altitudes above the ground, direction FROM (meteorological).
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
