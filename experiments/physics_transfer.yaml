# Policies on the real dynamics (physics.md section 8): Table 2's scenarios a-f, double Q,
# trained on the grid (quick profile), then tested greedily on grid, surrogate and ode.
#   minibots sweep --config experiments/physics_transfer.yaml --out runs/transfer
#   bash experiments/physics_transfer.sh runs/transfer        # the three tests and plots
# 4 runs per scenario (not 20): the ode test costs about 0.6 s of CPU per robot per 10
# decisions (200,000 integration steps per 2-s decision), so its default is 100 test
# episodes per run; physics_transfer.sh tests ode on TRANSFER_ODE_EPISODES (default 10)
# at dt = 2e-5 (TRANSFER_ODE_DT).
# quick: 200,000 episodes, epsilon decay every 20 (as table2.yaml's quick profile).
base: ../configs/scenario_a.yaml
cells:
  - {algorithm: double}
grid:
  scenario: [a, b, c, d, e, f]
set: {train.runs: 4}
profiles:
  quick:
    set: {train.episodes: 200000, train.epsilon.every: 20}
  paper:
    set: {train.episodes: 25000000, train.epsilon.every: 2500}
