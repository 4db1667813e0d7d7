# The own drop (scenarios/own_drop_1500m.yaml) with the paper's guidance values instead of the
# derived ones (Slegers & Yakimenko 2011, section 6: away 450 m, cycle 125 m, turn radius
# 37.5 m, approach 7.5 s); everything else as there. For the planning search's measurements.
#
# A new user's own drop, unlike the paper's: 1500 m above the ground, released 3 km upwind on
# bearing 275 deg, a 2.99 kg version of the paper's canopy, a sheared and veering sounding
# (250-290 deg, 3-9 m/s); there with no `guidance` section (every guidance value derived).
# Illustrative: the site is example_site.yaml's; the sounding and the uncertainties are made up.
# The "Guidance defaults", "Planning search" and "Law options" work measures on this drop.
schema_version: 1
name: own_drop_1500m_paper_guidance
description: Own drop, 1500 m AGL, 3 km upwind, sheared sounding, 2.99 kg canopy, the paper's guidance values

# The own drop's vehicle: the base's inertia, which own_drop_1500m.yaml keeps implicitly (and is
# warned about), given here so that this file passes --strict; the same vehicle.
parafoil: {base: slegers2011, mass_kg: 2.99, Ixx_kgm2: 0.423, Iyy_kgm2: 0.401, Izz_kgm2: 0.052,
           Ixz_kgm2: 0.027}

site: {latitude_deg: 47.0, longitude_deg: 8.0, elevation_m: 420.0}
target: {north_m: 0.0, east_m: 0.0}

# Bearing clockwise from true north, from the target to the release: upwind of the ~275 deg wind.
release: {bearing_deg: 275.0, range_m: 3000.0, altitude_agl_m: 1500.0, heading_deg: 95.0}

guidance: {away_distance_m: 450.0, cycle_distance_m: 125.0, turn_radius_m: 37.5,
           approach_time_s: 7.5}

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
