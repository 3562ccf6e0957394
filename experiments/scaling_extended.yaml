# The cells of experiments/scaling.yaml whose learning curve had not reached its
# plateau at the paper's budget (its last fifth more than 1 point
# under the final success), trained at 2 times the budget, written by
#   python experiments/scaling_table.py --extend-sweep 2
#   minibots sweep --config experiments/scaling_extended.yaml \
#       --out experiments/results/scaling_extended --profile paper
base: ../configs/scenario_f.yaml
set:
  scenario: {family: ring, robots: 4}
  train.runs: 10
cells:
- {algorithm: double, scenario.board_cm: 30, scenario.robots: 5}
- {algorithm: double, scenario.board_cm: 30, scenario.robots: 6}
- {algorithm: single, scenario.board_cm: 30, scenario.robots: 5}
- {algorithm: single, scenario.board_cm: 30, scenario.robots: 6}
- {algorithm: double, scenario.board_cm: 40, scenario.robots: 6}
- {algorithm: double, scenario.board_cm: 40, scenario.robots: 8}
- {algorithm: single, scenario.board_cm: 40, scenario.robots: 2}
- {algorithm: single, scenario.board_cm: 40, scenario.robots: 6}
profiles:
  paper:
    set: {train.episodes: 50000000, train.epsilon.every: 5000, eval.curve_points: 50}
    when:
    - match: {algorithm: single}
      set: {train.episodes: 10000000, train.epsilon.every: 1000}
