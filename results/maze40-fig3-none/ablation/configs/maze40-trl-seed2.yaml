trl_train:
  task: maze40
  workers: 2
  variant: trl
  demonstrations: []
  max_env_steps: 3000000
  until: task_start
  drivers: sim
  goal: ''
  keyframes: ''
  preset: ''
  max_minutes: 600.0
  eval_episodes: 50
  no_final_eval: false
  record: false
  record_topics:
  - /trl/curriculum_node/phase_status
  - /trl/policy_node/stats
  record_storage: sqlite3
  bag: ''
/**/sim_node:
  ros__parameters:
    task: maze40
    max_steps: 1600
/**/curriculum_node:
  ros__parameters:
    phase_size: 20
    max_walk_steps: 20
    success_rollouts: 10
    phase_episode_budget: 5000
    walk_rule: self_avoiding
    candidate_max_steps: 400
    eq4_scaling: relative
    candidate_batch: 8
    candidate_learning: none
    seed: 2
/**/policy_node:
  ros__parameters:
    eval_every_steps: 100000
    eval_episodes: 10
    a3c:
      network: maze
      envs_per_worker: 8
      learning_rate: 0.0005
      seed: 2
/**/tendency_node:
  ros__parameters:
    seed: 2
