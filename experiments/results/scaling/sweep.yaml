# profile: paper
# --set: []
# Beyond the paper: the ring family (minibots/families.py) with n = 1-8 robots on the
# paper's 30 cm board and on a 40 cm board (the zone's size kept, centred), both
# algorithms, 10 runs each, 1000 greedy test episodes per run, the learning curve kept.
#   minibots sweep --config experiments/scaling.yaml --out runs/scaling [--profile paper]
#   python experiments/scaling_table.py    (table and figure from the compact results)
# quick: 200,000 episodes (decay every 20); paper: the paper's budgets, 25,000,000
# episodes / decay every 2,500 (double), 5,000,000 / 500 (single), 50 curve points.
base: ../configs/scenario_f.yaml
set: {scenario: {family: ring, robots: 4}, train.runs: 10}
cells:
  - {algorithm: double}
  - {algorithm: single}
grid:
  scenario.board_cm: [30, 40]
  scenario.robots: [1, 2, 3, 4, 5, 6, 8]
profiles:
  quick:
    set: {train.episodes: 200000, train.epsilon.every: 20}
  paper:
    set: {train.episodes: 25000000, train.epsilon.every: 2500, eval.curve_points: 50}
    when:
      - match: {algorithm: single}
        set: {train.episodes: 5000000, train.epsilon.every: 500}
