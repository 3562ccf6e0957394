# Per-decision statistics of the ode model (minibots calibrate), read by motion.model: surrogate.
# Body frame of the decision's start: forward travel, lateral drift (mm), rotation (deg); mean, std over samples.
format: minibots-calibration
version: 1
decision_s: 2.0
robots: 64
decisions: 4
seed: 0
robot:
  mass_kg: 0.1
  diameter_m: 0.05
  height_m: 0.045
  eccentric_mass_kg: 0.00021
  eccentricity_m: 0.00177
  axis_height_m: 0.003
  load_plane_y_m: 0.022
  leg_radius_m: 0.023
  yaw_inertia_kg_m2: 3.1e-05
  cm_height_m: 0.004
  cm_x_m: 0.0
  cm_y_m: 0.0
  mu_a: 0.4
  mu_b: 0.4
  mu_c: 0.4
  gravity_m_s2: 9.81
  motor: {resistance_ohm: 10.0, torque_constant_n_m_per_a: 0.001, inertia_kg_m2: 4.0e-09,
    viscous_loss_n_m_s: 1.0e-08, coulomb_loss_n_m: 1.0e-05, supply_v: 3.0}
  control: {period_s: 0.001, kp_v_s_per_rad: 0.004, ki_v_per_rad: 0.11, omega_nom_rad_s: 1050.0,
    omega_rotate_rad_s: 1050.0, noise: 0.05, noise_hold: control, phase_lock: true,
    decision_s: 2.0, heading_lo_deg: 1.5, heading_hi_deg: 6.0, reverse_allowed: false}
  solver: {dt_s: 1.0e-05, pgs_max_sweeps: 40, pgs_tolerance: 1.0e-07, stick_test: true}
situations:
  translate:
    samples: 256
    forward_mm: {mean: 2.9446410849270626, std: 0.01051722321518508}
    lateral_mm: {mean: -1.4792151095200757e-05, std: 0.000455837716387074}
    rotation_deg: {mean: -0.0005607162101631645, std: 0.02194896484618275}
  turn_ccw:
    samples: 256
    forward_mm: {mean: 0.0007489584878088346, std: 0.006344025333378242}
    lateral_mm: {mean: -0.0002973218667442338, std: 0.0008793324733689761}
    rotation_deg: {mean: 10.972928576352746, std: 0.04543339897186903}
  turn_cw:
    samples: 256
    forward_mm: {mean: -0.00039504983991221006, std: 0.0064026414588082}
    lateral_mm: {mean: 0.0004167850359579292, std: 0.0008985583502551228}
    rotation_deg: {mean: -10.977352883413893, std: 0.04147313166686427}
  rest_translate:
    samples: 64
    forward_mm: {mean: 2.939609213557789, std: 0.00891159949541655}
    lateral_mm: {mean: 4.286289040609323e-05, std: 0.0004267560799565029}
    rotation_deg: {mean: 0.003864753925114975, std: 0.02141880107531436}
  rest_turn:
    samples: 64
    forward_mm: {mean: 0.0009646584969678995, std: 0.007213146421897713}
    lateral_mm: {mean: -0.00032149460785881577, std: 0.0009955308857753785}
    rotation_deg: {mean: 10.950867076180119, std: 0.04215901130388886}
  switch_translate:
    samples: 64
    forward_mm: {mean: 2.944046661270034, std: 0.08073236510198223}
    lateral_mm: {mean: -0.01231533574402293, std: 0.02091091486270979}
    rotation_deg: {mean: 0.07825206408204086, std: 0.2105418307367995}
  switch_ccw:
    samples: 64
    forward_mm: {mean: 0.026927121523131592, std: 0.07574948067892694}
    lateral_mm: {mean: -0.014795847168815372, std: 0.02703643304518312}
    rotation_deg: {mean: 10.91500036228112, std: 0.19488988942757673}
  switch_cw:
    samples: 64
    forward_mm: {mean: 0.006073165848941338, std: 0.006894872259673525}
    lateral_mm: {mean: 0.005986141292982565, std: 0.0008146624622467284}
    rotation_deg: {mean: -10.892974715316376, std: 0.04901465274879606}
