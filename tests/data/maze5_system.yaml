# The system test's task: a 5 x 5 maze (layout seed 0, 12 steps from start to exit), small K, so that the
# whole suite runs its curriculum to the task start in about a minute.
trl_train:
  task: maze5
  workers: 2
  variant: trl
  keyframes: ''
  record_topics: [/trl/curriculum_node/phase_status, /trl/policy_node/stats, /trl/worker0/sim_node/image_raw]
  max_minutes: 6.0
  eval_episodes: 10
/**/sim_node:
  ros__parameters:
    task: maze5
    seed: 0
    max_steps: 60
/**/tendency_node:
  ros__parameters:
    epochs: 5
/**/curriculum_node:
  ros__parameters:
    phase_size: 6
    max_walk_steps: 6
    success_rollouts: 5
    phase_episode_budget: 2000
    final_window: 10
/**/policy_node:
  ros__parameters:
    checkpoint_every_steps: 5000
    a3c:
      network: maze
      learning_rate: 0.001
