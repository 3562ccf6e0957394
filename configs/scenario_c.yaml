# Scenario c (method.md section 2), double Q, the paper's settings on a quick budget:
# 20 runs x 200,000 episodes, epsilon decay every 20 episodes (the paper's 2,500 per
# 25,000,000 episodes, scaled to the budget). About a minute on 2 cores.
#   minibots train --config configs/scenario_c.yaml --out runs/scenario_c
scenario: c
algorithm: double
train:
  episodes: 200000
  runs: 20
  epsilon: {start: 0.9, decay: 0.999, every: 20, explore_fraction: 0.8}
