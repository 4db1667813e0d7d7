# A heavier payload under the Appendix 2 canopy: 2.6 kg instead of 2.3 kg, inertia scaled.
schema_version: 1
name: my_foil
description: Appendix 2 canopy with a 2.6 kg system
base: slegers2011
mass_kg: 2.6
Ixx_kgm2: 0.478
Iyy_kgm2: 0.453
Izz_kgm2: 0.059
