# A 1555 kg heavy-cargo parafoil: the parameter set of the public 6-DoF code
#   github.com/Ceaser626/Parafoil_sim, src/six_dof_parafoil.cpp (Parafoil::SetParameters),
# written for "Dynamic-model-based closed-loop guidance and control for heavy parafoil system
# precision landing", Aerospace Science and Technology (2024).
# Entered as printed (docs/reference/vehicle.md maps its terms): the Slegers-type model of the
# paper's Appendix 2 scaled to 1555 kg, with the canopy's coefficients about the mass centre,
# a 12 deg rigging (incidence) angle on the apparent mass, symmetric brake and a payload drag.
schema_version: 1
name: heavy_cargo_1555kg
description: 1555 kg heavy-cargo parafoil of a public 6-DoF code (100 m^2 canopy)

mass_kg: 1555.0
Ixx_kgm2: 5660.0          # J = diag(1.69e3 + 3.97e3, 8.5e2 + 1.71e3, 2.55e3 + 1.97e3)
Iyy_kgm2: 2560.0
Izz_kgm2: 4520.0
Ixz_kgm2: 0.0
canopy_area_m2: 100.0     # S_p
span_m: 14.3
chord_m: 5.8
incidence_deg: -12.0      # mu, orienting the apparent mass (C_B2P, as the paper's Gamma)
am_A_kg: 9.39             # m_a = diag(9.39, 18.75, 336.64), canopy axes
am_B_kg: 18.75
am_C_kg: 336.64
ai_P_kgm2: 4720.0         # J_a = diag(4.72e3, 4.4e2, 1.8e2), canopy axes
ai_Q_kgm2: 440.0
ai_R_kgm2: 180.0
xBM_m: 0.5                # r_B2M = (0.5, 0, -12)
zBM_m: -12.0

CD0: 0.25
CDa2: 0.12
CYb: 0.4
CL0: 0.091
CLa: 0.9
Cm0: 0.35
Cma: -0.72
Cmq: -1.49
Clb: -0.036
Clp: -0.84
Clr: -0.082
Cnb: -0.0015
Cnp: -0.082
Cnr: -0.27

# Inputs delta_l, delta_r in [0, 1] (fractions of full brake), delta_a = delta_r - delta_l,
# delta_s = min(delta_l, delta_r): dropsim's own convention.
brake_unit: fraction
brake_sign: right_minus_left
Clda: -0.0035
Cnda: 0.0115
CLds: 0.21
CDds: 0.05

# The payload's drag, -1/2 rho |v_a| S_s C_Ds v_a with S_s = 20 m^2 and C_Ds = 0.4, acting at
# the mass centre with the mass centre's air velocity.
payload_drag_area_m2: 20.0
payload_CD0: 0.4

air_density_kgpm3: 1.225
gravity_mps2: 9.8
