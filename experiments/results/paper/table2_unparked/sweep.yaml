# profile: paper
# --set: []
# Table 2 in the reading that matches the paper's f: robots parked on their goal neither
# block nor count as neighbours (env.parked_obstacles: false), scenarios c, e and f, both
# algorithms; otherwise the settings of table2.yaml.
#   minibots sweep --config experiments/table2_unparked.yaml --out runs/t2u [--profile paper]
base: ../configs/scenario_a.yaml
set: {env.parked_obstacles: false}
cells:
  - {algorithm: double}
  - {algorithm: single}
grid:
  scenario: [c, e, f]
profiles:
  quick:
    set: {train.episodes: 200000, train.epsilon.every: 20}
  paper:
    set: {train.episodes: 25000000, train.epsilon.every: 2500, eval.curve_points: 50}
    when:
      - match: {algorithm: single}
        set: {train.episodes: 5000000, train.epsilon.every: 500}
