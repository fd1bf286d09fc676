# written by trl train; run-folder paths are relative to this folder (see trl_tools.launch_plan)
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
  record: false
# end of launcher.yaml
