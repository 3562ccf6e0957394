# profile: paper
# --set: []
# Figure 5: the single robot (reward +-100, -1 per cm), learning curves of both algorithms
# and the path length of the final policies from random perimeter starts.
#   minibots sweep --config experiments/fig5_single.yaml --out runs/fig5 [--profile paper]
#   minibots plot curves runs/fig5/cells/*/run --out fig5.png
# quick: 100,000 episodes (decay every 10); paper: 25,000,000 / 2,500 (double),
# 5,000,000 / 500 (single).
base: ../configs/single.yaml
cells:
  - {algorithm: double}
  - {algorithm: single}
profiles:
  quick:
    set: {train.episodes: 100000, train.epsilon.every: 10}
  paper:
    set: {train.episodes: 25000000, train.epsilon.every: 2500, eval.curve_points: 50}
    when:
      - match: {algorithm: single}
        set: {train.episodes: 5000000, train.epsilon.every: 500}
