# written by trl train; run-folder paths are relative to this folder (see trl_tools.launch_plan)
trl_train:
  task: maze11
  workers: 2
  variant: trl
  keyframes: /work/exp/results/demonstrations/keyframes-maze11-detour.yaml
  record_topics:
  - /trl/curriculum_node/phase_status
  - /trl/policy_node/stats
  max_minutes: 50.0
  eval_episodes: 50
  until: task_start
  max_env_steps: 250000
  record: false
# end of launcher.yaml
