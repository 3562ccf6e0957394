# How much each reading the paper leaves open (method.md section 7) moves the results:
# scenario f, both algorithms, each switch flipped from its default alone, then the
# combinations that interact (the literal reading: per-step cost with a free time limit;
# the free time limit without parked obstacles).
#   minibots sweep --config experiments/readings.yaml --out runs/readings [--profile paper]
# quick: 10 runs x 200,000 episodes (decay every 20); paper: 20 runs, 25,000,000 / 2,500
# (double), 5,000,000 / 500 (single).
base: ../configs/scenario_f.yaml
cells:
  - {}
  - {reward.step_cost: per_step}
  - {train.truncation: bootstrap}
  - {env.move_order: sequential}
  - {reward.gradient: old}
  - {env.goal_obstacles: false}
  - {env.parked_obstacles: false}
  - {train.discount: per_cm}
  - {reward.step_cost: per_step, train.truncation: bootstrap}
  - {train.truncation: bootstrap, env.parked_obstacles: false}
grid:
  algorithm: [double, single]
profiles:
  quick:
    set: {train.runs: 10, train.episodes: 200000, train.epsilon.every: 20}
  paper:
    set: {train.runs: 20, train.episodes: 25000000, train.epsilon.every: 2500}
    when:
      - match: {algorithm: single}
        set: {train.episodes: 5000000, train.epsilon.every: 500}
