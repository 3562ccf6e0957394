# profile: paper
# --set: []
# The cells of experiments/scaling_extended.yaml whose learning curve had not reached its
# plateau at 2 times the paper's budget (its last fifth more than 1 point
# under the final success), trained at 4 times the budget, written by
#   python experiments/scaling_table.py --extend-sweep 4
#   minibots sweep --config experiments/scaling_extended_4x.yaml \
#       --out experiments/results/scaling_extended_4x --profile paper
base: ../configs/scenario_f.yaml
set:
  scenario: {family: ring, robots: 4}
  train.runs: 10
cells:
- {algorithm: single, scenario.board_cm: 30, scenario.robots: 5}
- {algorithm: single, scenario.board_cm: 30, scenario.robots: 6}
- {algorithm: double, scenario.board_cm: 40, scenario.robots: 8}
- {algorithm: single, scenario.board_cm: 40, scenario.robots: 6}
profiles:
  paper:
    set: {train.episodes: 100000000, train.epsilon.every: 10000, eval.curve_points: 50}
    when:
    - match: {algorithm: single}
      set: {train.episodes: 20000000, train.epsilon.every: 2000}
