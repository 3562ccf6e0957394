# profile: paper
# --set: []
# Figure 7: the reward study, scenario f, single Q, k x c (28 pairs), 1000 test episodes.
#   minibots sweep --config experiments/fig7_kc.yaml --out runs/fig7 [--profile paper]
#   minibots plot sweep runs/fig7/sweep.csv --out fig7.png
# quick: 10 runs x 100,000 episodes (decay every 10); paper: 20 runs x 5,000,000 (500).
base: ../configs/scenario_f.yaml
set: {algorithm: single}
grid:
  reward.k: [0.5, 1, 5, 10]
  reward.c: [0.25, 0.5, 0.75, 1, 2, 3, 5]
profiles:
  quick:
    set: {train.runs: 10, train.episodes: 100000, train.epsilon.every: 10}
  paper:
    set: {train.runs: 20, train.episodes: 5000000, train.epsilon.every: 500}
