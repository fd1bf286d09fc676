# trl train maze40: the paper's 40 x 40 maze (App. C; shipped layout trl_sim/models/maze/maze40.txt).
# Hours on 2 cores, not minutes: the paper trained it with 8-12 A3C threads on a GPU; the embedded engine
# (--engine embedded) runs 3 M env steps in ~11 minutes here. The curriculum's options below are not the paper's:
# the ones that went farthest in the measured runs (docs/results.md, maze40 on the embedded engine);
# --preset paper sets them back to Alg. 2 as the paper writes it.
trl_train:
  task: maze40
  workers: 2
  variant: trl
  keyframes: ''
  record_topics: [/trl/curriculum_node/phase_status, /trl/policy_node/stats]
  max_minutes: 600.0
  eval_episodes: 50
/**/sim_node:
  ros__parameters:
    task: maze40
    max_steps: 1600          # N^2 steps (the paper gives no limit)
/**/curriculum_node:
  ros__parameters:
    phase_size: 20
    max_walk_steps: 20
    success_rollouts: 10
    phase_episode_budget: 5000
    walk_rule: self_avoiding   # walks that travel along corridors (default uniform, the paper's)
    candidate_max_steps: 400   # SuccessRate episodes stop after 400 steps (default 0: the task's 1,600)
    eq4_scaling: relative      # Eq. 4's sigmoid on (N_i - mean N) / mean N (default paper: x_i fell to 1 after phase 3)
    candidate_batch: 8         # 8 candidates measured side by side across the 16 lanes (default 1: one at a time)
    candidate_learning: none   # candidates' episodes measure, train nothing: its policy went uniform latest (none of
                               # 3 runs by 3 M, one at 5.0 M; default all; docs/results.md, 2026-12-25)
/**/policy_node:
  ros__parameters:
    eval_every_steps: 100000    # the task-start curve (task_start_eval.csv); failing episodes run their 1,600 steps
    eval_episodes: 10
    a3c:
      network: maze
      envs_per_worker: 8        # the suite: 1,321 env steps/s at 8 (221 at 1, one candidate at a time; README, Benchmarks)
      learning_rate: 0.0005
