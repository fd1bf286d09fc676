trl_train:
  task: maze11
  workers: 2
  variant: trl
  keyframes: /work/exp/results/demonstrations/keyframes-maze11.yaml
  record_topics:
  - /trl/curriculum_node/phase_status
  - /trl/policy_node/stats
  max_minutes: 50.0
  eval_episodes: 50
  until: task_start
  max_env_steps: 250000
/**/sim_node:
  ros__parameters:
    task: maze11
    seed: 1
    max_steps: 200
/**/tendency_node:
  ros__parameters:
    epochs: 20
    seed: 1
/**/curriculum_node:
  ros__parameters:
    phase_size: 10
    max_walk_steps: 10
    success_rollouts: 10
    phase_episode_budget: 3000
    final_window: 50
    seed: 1
/**/policy_node:
  ros__parameters:
    eval_every_steps: 5000
    eval_episodes: 10
    checkpoint_every_steps: 20000
    a3c:
      network: maze
      learning_rate: 0.001
      t_max: 20
      seed: 1
