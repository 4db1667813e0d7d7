# A crew's run-in: the aircraft flies heading 100 deg at 65 m/s true airspeed, 1220 m above
# sea level (800 m above the drop zone), with a sounding from 250-290 deg behind it, and
# releases a stick of three bundles one second apart; each canopy opens 3 s after leaving.
# `dropsim plan --heading scenario` finds the LAR for releases on this heading, `dropsim brief`
# gives the window of the run-in across it and `dropsim run` flies the sticks
# (docs/guide/run-in-and-briefing.md). Illustrative: site, sounding and errors made up.
schema_version: 1
name: run_in_example
description: Run-in at 100 deg, 65 m/s, 800 m AGL over the example drop zone

parafoil: slegers2011

site: {latitude_deg: 47.0, longitude_deg: 8.0, elevation_m: 420.0}
target: {latitude_deg: 47.0107934, longitude_deg: 7.9960550}

# The nominal release (the plan moves it over the LAR); heading_deg is the aircraft's heading
# through the air (towards, true), the run-in's.
release: {bearing_deg: 280.0, range_m: 1500.0, altitude_msl_m: 1220.0, heading_deg: 100.0}

# The aircraft's true airspeed and the canopy's opening.
deployment: {aircraft_speed_mps: 65.0, opening_time_s: 3.0, altitude_loss_m: 30.0}

# Three bundles a pass, one second apart (--drops counts passes).
bundles: {count: 3, interval_s: 1.0}

atmosphere: {model: isa, temperature_offset_K: 0.0}
sensors: table1

wind:
  model: profile
  file: soundings/example_site.csv

dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 30.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 30.0}
    altitude_offset_m: {distribution: normal, mean: 0.0, std: 20.0}
  forecast:
    speed_scale: {distribution: normal, mean: 1.0, std: 0.15}
    rotation_deg: {distribution: normal, mean: 0.0, std: 15.0}

campaign:
  drops: 100
  seed: 20261224
