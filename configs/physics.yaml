# `minibots simulate`: the vibration-motor robot of shared/spec/physics.md section 3 (the
# robot: section below; every other key of the config is irrelevant to simulate). The values
# are the spec's defaults, written out where a study usually varies them.
#   minibots simulate --config configs/physics.yaml --out runs/sim_table --no-noise \
#       --pattern fwd,cw --omega 900,1000,1050,1100 --seconds 2     # section 5.1 table
#   minibots simulate --config configs/physics.yaml --out runs/sim_noise \
#       --pattern fwd,cw --robots 16 --seconds 2                     # section 5.4, first row
#   minibots simulate --config configs/physics.yaml --out runs/sim_heading --no-noise \
#       --heading 45 --seconds 12                                    # section 5.5 demo
#   minibots calibrate --config configs/physics.yaml \
#       --out minibots/motion/calibration_default.yaml   # the surrogate's shipped calibration
robot:
  mu_a: 0.4
  mu_b: 0.4
  mu_c: 0.4
  control:
    omega_nom_rad_s: 1050.0
    noise: 0.05
    noise_hold: control
    phase_lock: true
    reverse_allowed: false
  solver:
    dt_s: 1.0e-05
