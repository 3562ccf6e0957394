# profile: paper
# --set: []
# Scenario f at the paper's budget, reading by reading (issue "which reading of the paper
# gives 97.77 %"): each open reading of docs/method.md section 9 flipped alone, the
# combinations f's path and failure columns point to, and the step limit (the paper
# states none; train.max_steps 200 is this project's choice, training and test alike).
# The default reading and env.parked_obstacles: false alone are Table 2's f cells
# (experiments/results/paper/table2, table2_unparked) and are not trained again.
#   minibots sweep --config experiments/readings_paper.yaml \
#       --out experiments/results/paper/readings --profile paper
# paper: double Q 10 runs x 25,000,000 episodes (decay every 2,500), single Q 20 runs x
# 5,000,000 (500), 1000 test episodes per run, 50 learning-curve points.
base: ../configs/scenario_f.yaml
cells:
  - {reward.step_cost: per_step}
  - {train.truncation: bootstrap}
  - {env.move_order: sequential}
  - {reward.gradient: old}
  - {env.goal_obstacles: false}
  - {train.discount: per_cm}
  - {reward.step_cost: per_step, train.truncation: bootstrap}
  - {env.parked_obstacles: false, train.truncation: bootstrap}
  - {env.parked_obstacles: false, reward.step_cost: per_step}
  - {env.parked_obstacles: false, env.move_order: sequential}
  - {train.max_steps: 400}
  - {train.max_steps: 1000}
  - {train.max_steps: 400, env.parked_obstacles: false}
  - {train.max_steps: 1000, env.parked_obstacles: false}
grid:
  algorithm: [double, single]
profiles:
  paper:
    set: {train.runs: 10, train.episodes: 25000000, train.epsilon.every: 2500,
          eval.curve_points: 50}
    when:
      - match: {algorithm: single}
        set: {train.runs: 20, train.episodes: 5000000, train.epsilon.every: 500}
