# written by trl train; run-folder paths are relative to this folder (see trl_tools.launch_plan)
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
    run_dir: .
    variant: trl
    goal_file: goal.yaml
/**/policy_node:
  ros__parameters:
    eval_every_steps: 100000
    eval_episodes: 10
    a3c:
      network: maze
      envs_per_worker: 8
      learning_rate: 0.0005
      seed: 2
      workers: 2
    run_dir: .
    variant: trl
    max_env_steps: 3000000
/**/tendency_node:
  ros__parameters:
    seed: 2
    run_dir: .
    task_spec: /trl/worker0/sim_node/env0/task_spec
# end of params.yaml
