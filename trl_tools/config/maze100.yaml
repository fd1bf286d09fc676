# trl train maze100: the paper's 100 x 100 maze with its 8 keyframes (Sec. 5.3; shipped
# trl_sim/models/maze/maze100.txt and maze100_keyframes.yaml). Many hours on 2 cores.
trl_train:
  task: maze100
  workers: 2
  variant: trl
  keyframes: shipped
  record_topics: [/trl/curriculum_node/phase_status, /trl/policy_node/stats]
  max_minutes: 1440.0
  eval_episodes: 50
/**/sim_node:
  ros__parameters:
    task: maze100
    max_steps: 10000
/**/curriculum_node:
  ros__parameters:
    phase_size: 20
    max_walk_steps: 40
    success_rollouts: 10
/**/policy_node:
  ros__parameters:
    eval_every_steps: 100000     # the task-start curve (task_start_eval.csv)  # failing episodes run their 10,000 steps
    eval_episodes: 5
    a3c:
      network: maze
      learning_rate: 0.0005
