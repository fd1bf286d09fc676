# written by trl train; run-folder paths are relative to this folder (see trl_tools.launch_plan)
/**/sim_node:
  ros__parameters:
    task: maze11
    seed: 1
    max_steps: 200
/**/tendency_node:
  ros__parameters:
    epochs: 20
    seed: 2
    run_dir: .
/**/curriculum_node:
  ros__parameters:
    phase_size: 10
    max_walk_steps: 10
    success_rollouts: 10
    phase_episode_budget: 3000
    final_window: 50
    seed: 2
    run_dir: .
    variant: trl
    goal_file: goal.yaml
    keyframes_file: keyframes.yaml
/**/policy_node:
  ros__parameters:
    eval_every_steps: 5000
    eval_episodes: 10
    checkpoint_every_steps: 20000
    a3c:
      network: maze
      learning_rate: 0.001
      t_max: 20
      seed: 2
      workers: 2
    run_dir: .
    variant: trl
    max_env_steps: 250000
# end of params.yaml
