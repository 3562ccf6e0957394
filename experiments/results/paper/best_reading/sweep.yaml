# profile: paper
# --set: []
# Table 2's scenarios a-e in the f reading nearest the paper:
#   train.truncation: bootstrap (worse f cell 2.32 x the target of 1 point and 5 %)
# written from the f readings by
#   python experiments/readings_paper_table.py --best-sweep
#   minibots sweep --config experiments/table2_best_reading.yaml \
#       --out experiments/results/paper/best_reading --profile paper
base: ../configs/scenario_a.yaml
set: {train.truncation: bootstrap}
cells:
- {algorithm: double}
- {algorithm: single}
grid:
  scenario: [a, b, c, d, e]
profiles:
  quick:
    set: {train.episodes: 200000, train.epsilon.every: 20}
  paper:
    set: {train.episodes: 25000000, train.epsilon.every: 2500, eval.curve_points: 50}
    when:
    - match: {algorithm: single}
      set: {train.episodes: 5000000, train.epsilon.every: 500}
