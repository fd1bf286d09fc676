trl_train:
  task: mario
  workers: 2
  variant: curiosity
  keyframes: shipped
  record_topics:
  - /trl/curriculum_node/phase_status
  - /trl/policy_node/stats
  - /trl/worker0/sim_node/image_raw
  max_minutes: 600.0
  eval_episodes: 20
  until: task_start
  max_env_steps: 60000
/**/sim_node:
  ros__parameters:
    task: mario
    max_steps: 1000
/**/tendency_node:
  ros__parameters:
    epochs: 20
    seed: 0
/**/curriculum_node:
  ros__parameters:
    phase_size: 20
    max_walk_steps: 20
    success_rollouts: 10
    seed: 0
/**/policy_node:
  ros__parameters:
    eval_every_steps: 20000
    eval_episodes: 10
    progress_extra: x
    progress_from: 2.5
    progress_to: 197.5625
    a3c:
      network: mario
      learning_rate: 0.0001
      seed: 0
