# A made-up 12 kg parafoil under a 4 m^2 canopy of 3 m span: no real system, a vehicle unlike
# the paper's on which the derived guidance values are checked (docs/validation/guidance-defaults.md).
# Assumptions, stated because there is no source to check them against:
# - aerodynamic coefficients: the paper's nondimensional set (Slegers & Yakimenko 2011,
#   Appendix 2, the `slegers2011` base), a textbook low-aspect-ratio parafoil polar;
#   coefficients per unit area carry over to a larger canopy of the same shape;
# - geometry: the paper's canopy scaled by k = sqrt(4 / 1.1) = 1.907 in every length
#   (span 3 m instead of k x 1.35 = 2.57 m: a slightly higher aspect ratio, 2.25 against 2.43
#   for the chord below; kept, the span is what the brief gave);
# - inertia: the base's scaled by mass and length squared, (12 / 2.3) k^2 = 18.97;
#   apparent mass by k^3 = 6.93 and apparent inertia by k^5 = 25.2 (both go as rho l^3 and
#   rho l^5); the apparent-mass centre and the brake travel by k.
# Its wing loading, 3.0 kg/m^2 against the paper's 2.09, makes it fly about sqrt(1.44) = 1.2
# times faster at the same glide (`dropsim trim --parafoil vehicles/madeup_12kg.yaml`).
schema_version: 1
name: madeup_12kg
description: Made-up 12 kg parafoil, 4 m^2, span 3 m, the paper's coefficients (illustrative)
base: slegers2011

mass_kg: 12.0
canopy_area_m2: 4.0
span_m: 3.0
chord_m: 1.333
Ixx_kgm2: 8.025
Iyy_kgm2: 7.608
Izz_kgm2: 0.987
Ixz_kgm2: 0.512
am_A_kg: 0.0832
am_B_kg: 0.2219
am_C_kg: 2.933
ai_P_kgm2: 1.362
ai_Q_kgm2: 3.278
ai_R_kgm2: 0.0605
xBM_m: 0.095
zBM_m: -2.098
brake_max_m: 0.248
