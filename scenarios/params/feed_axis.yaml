description: >
  Parameters of the crawler guide rail dual drive feed axis (docs/MODEL.md section 4; the paper's
  Table 1 is lost; the identification: docs/identification.md). Tags: S sourced, D derived from S values, A assumed, C identified (docs/plans/identification-4.md).
  The first identification is kept as the sets *_id1 (scenarios single_drive_id1.yaml, dual_drive_id1.yaml). Set names are applied whole to the blocks of the
  same parameter names: screw_A -> screw_beam, motor_A/motor_B + drive_gains (or drive_gains_stiff) -> motor_loop,
  rail_B + rail_support_friction + crawler_B -> crawler_belt, table_rail_friction -> lugre,
  transmission -> feed_profile.

parameter_sets:
  screw_A:
    E: {value: 2.06e11 Pa, tag: A, source: "steel, docs/MODEL.md section 4"}
    G: {value: 7.92e10 Pa, tag: A, source: "steel, docs/MODEL.md section 4"}
    rho: {value: 7850 kg/m^3, tag: A, source: "steel, docs/MODEL.md section 4"}
    d: {value: 25 mm, tag: A, source: "screw diameter, docs/MODEL.md section 4"}
    lead: {value: 5 mm, tag: A, source: "screw lead, docs/MODEL.md section 4"}
    length: {value: 1.0 m, tag: A, source: "screw length, docs/MODEL.md section 4"}
    n_elements: {value: 20, tag: A, source: "rod elements, docs/MODEL.md section 4 (FE error < 1 % on the first 3 modes)"}
    k_b: {value: 5e8 N/m, tag: A, source: "fixed-end bearing axial stiffness, docs/MODEL.md section 4"}
    k_n: {value: 4e8 N/m, tag: A, source: "nut axial stiffness, docs/MODEL.md section 4"}
    c_n: {value: 4.4e3 N*s/m, tag: A, source: "nut damping: zeta 0.02 of the table on the nut alone, 2*0.02*sqrt(k_n*m_t)"}
    k_c: {value: 1.5e4 N*m/rad, tag: A, source: "coupling torsional stiffness, docs/MODEL.md section 4"}
    c_c: {value: 0.065 N*m*s/rad, tag: A, source: "coupling damping: zeta 0.02 of the rotor on the coupling, 2*0.02*sqrt(k_c*J_m)"}
    zeta: {value: 0.022, tag: A, source: "joint (bearing + nut) modal damping of the first axial mode, range 0.01-0.05 (docs/identification-damping.md M2), log-middle; fixed before the fit (docs/plans/identification-2.md section 0)"}
    J_rotor: {value: 1.74e-4 kg*m^2, tag: S, source: "Yaskawa SGMSH-10AA rotor inertia (motor A)"}
    m_t: {value: 30 kg, tag: A, source: "table moving mass, as Vicente et al. 2012"}
    nut_position: {value: 0.5 m, tag: A, source: "paper assumption (1): stiffness at the table's centre position, L/2"}
    nut_follows_table: {value: false, tag: A, source: "paper assumption (1)"}

  motor_A:
    K_t: {value: 0.636 N*m/A, tag: S, source: "Yaskawa SGMSH-10AA catalogue, per A rms"}
    K_e: {value: 0.636 V*s/rad, tag: D, source: "DC-equivalent form: K_e = K_t in SI (power balance)"}
    R: {value: 0.674 ohm, tag: D, source: "from the catalogue time constants, docs/MODEL.md section 4"}
    L: {value: 4.79 mH, tag: D, source: "from T_el = 7.1 ms, docs/MODEL.md section 4"}
    T_c: {value: 0.05 N*m, tag: A, source: "motor Coulomb torque, docs/MODEL.md section 4"}
    omega_s: {value: 0.05 rad/s, tag: A, source: "tanh smoothing of T_c; T_c/omega_s*h/J_rotor = 0.57 < 2 at h = 1e-4 s"}
    i_max: {value: 15 A, tag: D, source: "peak torque 9.54 N*m / K_t 0.636 N*m/A"}
    U_dc: {value: 310 V, tag: A, source: "DC bus of a 200 V class drive (sqrt(2)*220 V)"}

  motor_B:
    K_t: {value: 0.636 N*m/A, tag: S, source: "same motor type as A: Yaskawa SGMSH-10AA"}
    K_e: {value: 0.636 V*s/rad, tag: D, source: "DC-equivalent form: K_e = K_t in SI"}
    R: {value: 0.674 ohm, tag: D, source: "docs/MODEL.md section 4"}
    L: {value: 4.79 mH, tag: D, source: "docs/MODEL.md section 4"}
    T_c: {value: 0.05 N*m, tag: A, source: "motor Coulomb torque, docs/MODEL.md section 4"}
    omega_s: {value: 0.05 rad/s, tag: A, source: "tanh smoothing of T_c"}
    i_max: {value: 15 A, tag: D, source: "peak torque 9.54 N*m / K_t"}
    U_dc: {value: 310 V, tag: A, source: "DC bus of a 200 V class drive"}

  drive_gains:           # the identified set (docs/plans/identification-4.md, accepted)
    K_pp: {value: 4.173063 1/s, tag: C, source: "position P, no feedforward; U6 identified on T1 + T3, docs/plans/identification-4.md (result identification-4-result.json: T1-T4 met, accepted)"}
    K_vp: {value: 0.02279259 A*s/rad, tag: C, source: "velocity PI, crossover f_v = 4.670 Hz identified (U1) on T1 + T3: 2*pi*f_v*J_total/K_t, J_total = 4.94e-4 kg*m^2, docs/plans/identification-4.md (result identification-4-result.json: T1-T4 met, accepted)"}
    T_i: {value: 0.04282388 s, tag: D, source: "velocity PI integral time tied to the crossover: T_i = 0.2/f_v"}
    K_cp: {value: 30.1 V/A, tag: D, source: "current PI, 1 kHz: 2*pi*1000*L"}
    K_ci: {value: 4235 V/(A*s), tag: D, source: "current PI zero on R/L: K_cp*R/L"}

  drive_gains_stiff:     # NOT the paper's case: a stiff servo trades stick-slip for chain flutter
    K_pp: {value: 2 1/s, tag: A, source: "as drive_gains"}
    K_vp: {value: 0.098 A*s/rad, tag: A, source: "the first assumption: velocity PI, 20 Hz crossover on J_total = 4.94e-4 kg*m^2; reflected damping 7x the steepest Stribeck slope, so no stick-slip (docs/MODEL.md section 5)"}
    T_i: {value: 10 ms, tag: A, source: "the first assumption, with the 20 Hz crossover"}
    K_cp: {value: 30.1 V/A, tag: D, source: "current PI, 1 kHz: 2*pi*1000*L"}
    K_ci: {value: 4235 V/(A*s), tag: D, source: "current PI zero on R/L: K_cp*R/L"}

  rail_B:
    J_rotor: {value: 1.74e-4 kg*m^2, tag: S, source: "Yaskawa SGMSH-10AA rotor inertia (motor B)"}
    m_r: {value: 30 kg, tag: A, source: "rail moving mass, docs/MODEL.md section 4"}
    r_B: {value: 7.957747154594767e-4 m/rad, tag: D, source: "R_w/i with wheel radius 40 mm and ratio 50.27 (= r_A), docs/MODEL.md section 4"}

  table_rail_friction:
    sigma0: {value: 3.16e6 N/m, tag: A, source: "pre-sliding stiffness, range 1e6-1e7 N/m (Fc/sigma0 1.5-15 um; docs/identification-damping.md M5), log-middle; fixed before the fit (docs/plans/identification-2.md section 0)"}
    sigma1: {value: 3e3 N*s/m, tag: A, source: "docs/MODEL.md section 4"}
    sigma2: {value: 200 N*s/m, tag: A, source: "docs/MODEL.md section 4"}
    Fc: {value: 15 N, tag: A, source: "docs/MODEL.md section 4"}
    Fs: {value: 88.77753 N, tag: C, source: "static friction, U2 identified, docs/plans/identification-4.md (result identification-4-result.json: T1-T4 met, accepted); Fs/Fc = 5.9: above the 2-3 usual for lubricated steel (a credibility flag, docs/MODEL.md section 7)"}
    vs: {value: 1.93678 mm/s, tag: C, source: "Stribeck velocity, U3 identified, docs/plans/identification-4.md (result identification-4-result.json: T1-T4 met, accepted)"}
    vd: {value: 0.645777 mm/s, tag: D, source: "sigma1(v) = sigma1 exp(-(v/vd)^2): the largest vd with sigma1(v)|v g'(v)|/g(v) <= sigma2 at every v (rule D1, docs/identification.md)"}

  rail_support_friction:
    sigma0: {value: 3.16e6 N/m, tag: A, source: "pre-sliding stiffness, range 1e6-1e7 N/m (Fc/sigma0 1.5-15 um; docs/identification-damping.md M5), log-middle; fixed before the fit (docs/plans/identification-2.md section 0)"}
    sigma1: {value: 3e3 N*s/m, tag: A, source: "docs/MODEL.md section 4"}
    sigma2: {value: 100 N*s/m, tag: A, source: "docs/MODEL.md section 4"}
    Fc: {value: 6 N, tag: A, source: "docs/MODEL.md section 4"}
    Fs: {value: 69.88702 N, tag: C, source: "static friction, U4 identified, docs/plans/identification-4.md (result identification-4-result.json: T1-T4 met, accepted); Fs/Fc = 11.6: above the 2-3 usual for lubricated steel (a credibility flag, docs/MODEL.md section 7)"}
    vs: {value: 1.12467 mm/s, tag: C, source: "Stribeck velocity, U5 identified, docs/plans/identification-4.md (result identification-4-result.json: T1-T4 met, accepted)"}
    vd: {value: 0.25092 mm/s, tag: D, source: "sigma1(v) = sigma1 exp(-(v/vd)^2): the largest vd with sigma1(v)|v g'(v)|/g(v) <= sigma2 at every v (rule D1, docs/identification.md)"}

  # ---- identified-1: the first identification (docs/identification.md), kept whole as a labelled
  # alternative (scenarios single_drive_id1.yaml, dual_drive_id1.yaml); not the default.

  screw_A_id1:
    E: {value: 2.06e11 Pa, tag: A, source: "steel, docs/MODEL.md section 4"}
    G: {value: 7.92e10 Pa, tag: A, source: "steel, docs/MODEL.md section 4"}
    rho: {value: 7850 kg/m^3, tag: A, source: "steel, docs/MODEL.md section 4"}
    d: {value: 25 mm, tag: A, source: "screw diameter, docs/MODEL.md section 4"}
    lead: {value: 5 mm, tag: A, source: "screw lead, docs/MODEL.md section 4"}
    length: {value: 1.0 m, tag: A, source: "screw length, docs/MODEL.md section 4"}
    n_elements: {value: 20, tag: A, source: "rod elements, docs/MODEL.md section 4 (FE error < 1 % on the first 3 modes)"}
    k_b: {value: 5e8 N/m, tag: A, source: "fixed-end bearing axial stiffness, docs/MODEL.md section 4"}
    k_n: {value: 4e8 N/m, tag: A, source: "nut axial stiffness, docs/MODEL.md section 4"}
    c_n: {value: 4.4e3 N*s/m, tag: A, source: "nut damping: zeta 0.02 of the table on the nut alone, 2*0.02*sqrt(k_n*m_t)"}
    k_c: {value: 1.5e4 N*m/rad, tag: A, source: "coupling torsional stiffness, docs/MODEL.md section 4"}
    c_c: {value: 0.065 N*m*s/rad, tag: A, source: "coupling damping: zeta 0.02 of the rotor on the coupling, 2*0.02*sqrt(k_c*J_m)"}
    zeta: {value: 0.05, tag: A, source: "modal damping of screw + bearing, upper end of the range 0.01-0.05 of docs/MODEL.md section 3; needed with sigma1(v) to keep the 295 Hz chain mode stable (docs/identification.md)"}
    J_rotor: {value: 1.74e-4 kg*m^2, tag: S, source: "Yaskawa SGMSH-10AA rotor inertia (motor A)"}
    m_t: {value: 30 kg, tag: A, source: "table moving mass, as Vicente et al. 2012"}
    nut_position: {value: 0.5 m, tag: A, source: "paper assumption (1): stiffness at the table's centre position, L/2"}
    nut_follows_table: {value: false, tag: A, source: "paper assumption (1)"}

  drive_gains_id1:
    K_pp: {value: 2 1/s, tag: A, source: "position P, no feedforward; chosen (about 2 s approach), not fitted, docs/MODEL.md section 4"}
    K_vp: {value: 6.1004e-3 A*s/rad, tag: C, source: "velocity PI, crossover f_v = 1.25 Hz identified on R1 (V_cr single 2.5 mm/s): 2*pi*f_v*J_total/K_t, J_total = 4.94e-4 kg*m^2, docs/identification.md U1"}
    T_i: {value: 0.16 s, tag: D, source: "velocity PI integral time tied to the crossover: T_i = 0.2/f_v (the ratio of the first design, 20 Hz / 10 ms), docs/identification.md U1"}
    K_cp: {value: 30.1 V/A, tag: D, source: "current PI, 1 kHz: 2*pi*1000*L"}
    K_ci: {value: 4235 V/(A*s), tag: D, source: "current PI zero on R/L: K_cp*R/L"}

  table_rail_friction_id1:
    sigma0: {value: 1e7 N/m, tag: A, source: "docs/MODEL.md section 4"}
    sigma1: {value: 3e3 N*s/m, tag: A, source: "docs/MODEL.md section 4"}
    sigma2: {value: 200 N*s/m, tag: A, source: "docs/MODEL.md section 4"}
    Fc: {value: 15 N, tag: A, source: "docs/MODEL.md section 4"}
    Fs: {value: 35 N, tag: A, source: "docs/MODEL.md section 4"}
    vs: {value: 1.80 mm/s, tag: C, source: "Stribeck velocity, identified on R1 with f_v = 1.25 Hz (first fit at 2 % resolution; benchmarks/calibrate_friction.py at 1 % gives 1.811; V_cr single 2.491 mm/s with 1.80; start 1.4 mm/s), docs/identification.md U2"}
    vd: {value: 0.7437 mm/s, tag: D, source: "sigma1(v) = sigma1 exp(-(v/vd)^2): the largest vd with sigma1(v)|v g'(v)|/g(v) <= sigma2 at every v (vd = 0.413 vs), docs/identification.md D1"}

  rail_support_friction_id1:
    sigma0: {value: 1e7 N/m, tag: A, source: "docs/MODEL.md section 4"}
    sigma1: {value: 3e3 N*s/m, tag: A, source: "docs/MODEL.md section 4"}
    sigma2: {value: 100 N*s/m, tag: A, source: "docs/MODEL.md section 4"}
    Fc: {value: 6 N, tag: A, source: "docs/MODEL.md section 4"}
    Fs: {value: 25 N, tag: C, source: "static friction of the rail support, identified on R2 (V_cr dual 1.194 mm/s; benchmarks/calibrate_friction.py gives 25.25 N at 2 % resolution; start 14 N), docs/identification.md amendment 3"}
    vs: {value: 0.8 mm/s, tag: A, source: "starting value of docs/MODEL.md section 4, kept"}
    vd: {value: 0.1968 mm/s, tag: D, source: "the largest vd with sigma1(v)|v g'(v)|/g(v) <= sigma2 at every v, docs/identification.md D1"}

derived_sets:
  crawler_B:
    rule: stiffness_equivalence     # k_cr, c_cr, J_wheel (crawlerfeed/equivalence.py)
    from: [screw_A, rail_B]
  transmission:
    rule: transmission_ratios       # r_A = lead/(2 pi), r_B
    from: [screw_A, rail_B]
  crawler_B_id1:
    rule: stiffness_equivalence
    from: [screw_A_id1, rail_B]
