# trl train maze11: an 11 x 11 maze (layout seed 1) whose exit is 38 steps from the start, farther than the
# 9 x 9 view reaches: random episodes of 200 steps never find it (0 of 400), and A3C from the task start alone
# had 0 % task-start success after 200k env steps (in-process, 2 workers). The case a reverse curriculum is for.
trl_train:
  task: maze11
  workers: 2                 # A3C workers, each with its own sim node
  variant: trl               # trl | rcg | plain | plain_a3c (no curriculum)
  keyframes: ''
  record_topics: [/trl/curriculum_node/phase_status, /trl/policy_node/stats]
  max_minutes: 20.0
  eval_episodes: 50          # the final evaluation from the task start
/**/sim_node:
  ros__parameters:
    task: maze11
    seed: 1                  # layout seed of the generated maze
    max_steps: 200
/**/tendency_node:
  ros__parameters:
    epochs: 20
/**/curriculum_node:
  ros__parameters:
    phase_size: 10           # K
    max_walk_steps: 10       # x_max of Eq. 4
    success_rollouts: 10     # m
    phase_episode_budget: 3000
    final_window: 50
/**/policy_node:
  ros__parameters:
    eval_every_steps: 5000   # the task-start curve (task_start_eval.csv)
    eval_episodes: 10
    checkpoint_every_steps: 20000
    a3c:
      network: maze
      learning_rate: 0.001
      t_max: 20
