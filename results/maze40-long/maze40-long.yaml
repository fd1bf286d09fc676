# trl train maze40: the paper's 40 x 40 maze (App. C; shipped layout trl_sim/models/maze/maze40.txt).
# Hours on 2 cores, not minutes: the paper trained it with 8-12 A3C threads on a GPU.
# results/maze40-long: results/maze40-batch8 (candidates 8 at a time) with 15 M env steps instead of 3 M, candidate
# episodes capped at 600 steps (the task start is 343 out), the task-start evaluation every 250,000: how far it gets.
trl_train:
  task: maze40
  workers: 2
  variant: trl
  keyframes: ''
  record_topics: [/trl/curriculum_node/phase_status, /trl/policy_node/stats]
  max_minutes: 600.0
  eval_episodes: 50
  max_env_steps: 15000000
/**/sim_node:
  ros__parameters:
    task: maze40
    max_steps: 1600          # N^2 steps (the paper gives no limit)
/**/curriculum_node:
  ros__parameters:
    phase_size: 20
    max_walk_steps: 20
    walk_rule: self_avoiding   # each action among those reaching a cell the walk has not visited (default uniform, the paper's)
    candidate_max_steps: 600   # SuccessRate episodes stop after 600 steps (default 0: the task's 1,600); the task start is 343 steps out
    success_rollouts: 10
    eq4_scaling: relative      # (N_i - mean N) / mean N in Eq. 4's sigmoid (default paper: N_i - mean N)
    candidate_batch: 8         # candidates measured side by side, 8 x 10 tickets across the lanes (default 1)
    phase_episode_budget: 5000
/**/policy_node:
  ros__parameters:
    eval_every_steps: 250000    # the task-start curve (task_start_eval.csv)
    eval_episodes: 10
    a3c:
      network: maze
      envs_per_worker: 8
      learning_rate: 0.0005
