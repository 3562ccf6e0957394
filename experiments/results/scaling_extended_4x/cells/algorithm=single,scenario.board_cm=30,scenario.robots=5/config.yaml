scenario:
  name: ring5
  board_cm: 30
  zone:
    x: [12, 18]
    y: [12, 18]
  goals:
  - [15, 10]
  - [20, 13]
  - [19, 20]
  - [11, 20]
  - [10, 13]
  starts: perimeter
  min_spacing_cm: 10.0
  start_draw: spaced
algorithm: single
reward: {k: 1.0, c: 0.5, L: 1000.0, step_cost: per_cm, gradient: new}
train:
  episodes: 20000000
  runs: 10
  seed: 0
  gamma: 0.99
  eta: 0.01
  max_steps: 200
  truncation: fail
  discount: per_step
  parallel_episodes: 16
  checkpoint_every_s: 300.0
  epsilon: {start: 0.9, decay: 0.999, every: 2000, explore_fraction: 0.8}
env: {move_order: simultaneous, goal_obstacles: true, parked_obstacles: true}
eval: {episodes: 1000, curve_points: 50, curve_episodes: 100, seed: null}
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
motion: {model: grid, action: cell, decision_s: null, check_s: 0.01, max_decisions: 2000,
  steer_s: 0.1, arrive_mm: 0.2, move_timeout_s: 60.0, cell_solver: fast, zone_check: region,
  board_margin_cm: 0.1, initial_heading: random, calibration: null}
