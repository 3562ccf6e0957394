# `make demo`: scenario a, double Q, 8 runs x 20,000 episodes (seconds once compiled).
#   minibots train --config configs/demo.yaml --out runs/demo --overwrite
scenario: a
algorithm: double
train:
  episodes: 20000
  runs: 8
  epsilon: {every: 4}
eval: {episodes: 1000, curve_points: 10}
