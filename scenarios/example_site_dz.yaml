# scenarios/example_site.yaml on its terrain, with its drop zone's boundary and two hazards:
# the same site, target, release, sounding and uncertainties, over a synthetic terrain
# (rising 2 % towards the release, a 30 m hill 800 m short of the target) and with made-up
# polygons (benchmarks/example_site_terrain.py writes them; docs/guide/terrain-and-drop-zone.md
# walks through the keys).
schema_version: 1
name: example_site_dz
description: Example drop zone on its terrain, with a boundary and two hazards

parafoil: slegers2011

# The NED origin: WGS84 latitude/longitude, ground elevation above mean sea level, and the
# terrain (here the plain grid; a GeoTIFF elevation model is read the same way).
site:
  latitude_deg: 47.0
  longitude_deg: 8.0
  elevation_m: 420.0
  terrain: terrain/example_site_terrain.csv

# Where a bundle may land (the cleared area) and what it must miss: GeoJSON or KML polygons.
dz:
  boundary: dz/example_site_boundary.geojson
  hazards: [dz/example_site_road.geojson, dz/example_site_shed.kml]

# The target 1200 m north and 300 m west of the site, given geodetically; without an
# elevation_m its ground is the terrain's elevation there, which guidance aims at.
target: {latitude_deg: 47.0107934, longitude_deg: 7.9960550}

# Released 3 km from the target on bearing 275 deg (clockwise from true north, from the
# target to the release): upwind of a wind from about 275 deg. Altitude above the target's
# ground (the terrain's elevation under the target).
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
  drops: 200
  seed: 20261216
