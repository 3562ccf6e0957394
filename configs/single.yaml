# The single-robot case (method.md 4.1, the paper's Fig 5): one robot, goal (15, 11),
# start anywhere on the perimeter; reward +L / -L / -1 per step, L = 100, i.e. the general
# reward with no other robot and c = 1. Double Q on a quick budget: 20 runs x 100,000
# episodes, epsilon decay every 10 episodes (the paper's 500 per 5,000,000 scaled).
#   minibots train --config configs/single.yaml --out runs/single
scenario: single
algorithm: double
reward: {L: 100.0, c: 1.0}
train:
  episodes: 100000
  runs: 20
  epsilon: {start: 0.9, decay: 0.999, every: 10, explore_fraction: 0.8}
