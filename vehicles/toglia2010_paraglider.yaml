# A 148 kg autonomous paraglider: the 6-DoF model of
#   C. Toglia and M. Vendittelli, "Modeling and motion analysis of autonomous paragliders",
#   Technical report, Dipartimento di Informatica e Sistemistica (Department of Computer and
#   System Sciences Antonio Ruberti), Sapienza University of Rome (2010), section 3 with
#   Tables 1 and 2.
# Entered as printed, in the report's own terms (docs/reference/vehicle.md says how each
# maps). Its published behaviour, read off the 6-DoF curves of the report's figures, is what
# tests/unit/test_vehicles.py checks: glide ratio about 3.9 (Fig. 8b), pitch about +6 deg at trim
# (Fig. 9b), a steady spiral of about 53 m radius at delta_a = 20 deg (Fig. 10a).
schema_version: 1
name: toglia2010_paraglider
description: Toglia & Vendittelli (2010) 6-DoF paraglider, 135 kg payload under a 21 m^2 wing

# Table 1: payload 135 kg, a 0.5 m cube 0.5 m below the joint; canopy 13 kg, 7 x 3 x 0.3 m
# (b x c x t) 7.5 m above it. Each part's own inertia is the report's box formula (section
# 2.3); dropsim adds the parallel-axis terms about the system mass centre. Every position in
# this file is from the joint (the parts' reference point), z down.
parts:
  payload: {mass_kg: 135.0, x_m: 0.0, z_m: 0.5, box_m: [0.5, 0.5, 0.5]}
  canopy: {mass_kg: 13.0, x_m: 0.0, z_m: -7.5, box_m: [3.0, 7.0, 0.3]}   # x = chord, y = span

canopy_area_m2: 21.0      # Table 1, parafoil surface
span_m: 7.0
chord_m: 3.0
incidence_deg: 0.0        # no rigging angle: alpha is taken in the body axes (section 3)
aero_axes: body

# Section 3.1-3.2: the canopy's air velocity is taken at its centre, V_p = V_cm + omega x X_gp,
# and its force acts there (the moment X_gp x F_A about the mass centre).
aero_x_m: 0.0
aero_z_m: -7.5

# Section 3.2.1 and eq. (1): payload drag 1/2 rho S_b |V_b| C_D V_b at the payload, with
# S_b = 0.5 m^2 (Table 1) and C_D = CD0 + CDalpha alpha_b^2 from Table 2 (the table gives one
# pair for "parafoil and payload").
payload_drag_area_m2: 0.5
payload_CD0: 0.15
payload_CDa2: 1.0
payload_x_m: 0.0
payload_z_m: 0.5

# Apparent mass and inertia, eq. (3) and section 2.2.2: the Lissaman-Brown formulas for a
# planar canopy (arc a = 0; the report gives no arc) with b = 7, c = 3, t = 0.3 m,
# rho = 1.225 kg/m^3; diagonal in body axes, centred on the canopy (eq. 5: -V_p x M_F V_p).
am_A_kg: 0.5140           # 0.848 pi/4 rho t^2 b
am_B_kg: 0.08806          # 0.339 pi/4 rho t^2 c
am_C_kg: 42.43            # AR/(1+AR) pi/4 rho c^2 b
ai_P_kgm2: 145.59         # 0.055 AR/(1+AR) rho c^2 b^3
ai_Q_kgm2: 14.975         # 0.0308 AR/(1+AR) rho c^4 b
ai_R_kgm2: 2.0988         # 0.0555 rho t^2 b^3
xBM_m: 0.0
zBM_m: -7.5
munk_moment: true         # eq. (5), the term -V_p x M_F V_p

# Table 2, canopy coefficients (per rad), alpha from the canopy's own air velocity.
CL0: 0.4
CLa: 2.0
CD0: 0.15
CDa2: 1.0
CYb: 0.0                  # the model has no side force
Cm0: 0.018
Cma: -0.2
Cmq: -2.0
Clb: 0.0
Clp: -0.1
Clr: 0.0
Clphi: -0.05              # eq. (4): roll moment Clphi b phi
Cnb: 0.0
Cnp: 0.0
Cnr: -0.07

# Section 2.2.3, eqs. (6)-(7): flaps deflected in radians, delta_a = delta_left - delta_right,
# delta_s = min(left, right). The report writes the brake moments as 1/2 rho S |V|^2
# Cl_delta_a (b / t) delta_a, a factor b / t where the usual form has b; dropsim's form is
# qS b Clda delta_a, so its Clda is the printed 0.0021 / t and Cnda 0.004 / t (t = 0.3 m).
# The asymmetric flap's own lift and drag (0.0001 per rad each) are left out: below 0.01 % of
# the glide's CL and CD at 20 deg.
brake_unit: rad
brake_sign: left_minus_right
brake_max_deg: 20.0       # the largest deflection the report flies (Figs. 2, 3, 10); it states no limit
Clda: 0.007
Cnda: 0.013333
CLds: 0.21
CDds: 0.3
Cmds: 0.0

air_density_kgpm3: 1.225
gravity_mps2: 9.81
