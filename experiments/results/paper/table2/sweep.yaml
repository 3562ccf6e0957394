# profile: paper
# --set: []
# Table 2: scenarios a-f x {Double Q, Single Q}, the paper's settings (k = 1, c = 0.5,
# 20 runs, 1000 greedy test episodes per run, default readings of method.md section 7).
#   minibots sweep --config experiments/table2.yaml --out runs/table2 [--profile paper]
# quick: 200,000 episodes, epsilon decay every 20 (the paper's schedule shape).
# paper: 25,000,000 episodes / decay every 2,500 (double), 5,000,000 / 500 (single);
#        50 learning-curve points per run.
base: ../configs/scenario_a.yaml
cells:
  - {algorithm: double}
  - {algorithm: single}
grid:
  scenario: [a, b, c, d, e, f]
profiles:
  quick:
    set: {train.episodes: 200000, train.epsilon.every: 20}
  paper:
    set: {train.episodes: 25000000, train.epsilon.every: 2500, eval.curve_points: 50}
    when:
      - match: {algorithm: single}
        set: {train.episodes: 5000000, train.epsilon.every: 500}
