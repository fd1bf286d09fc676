# trl train pick_and_place: the recurrent pick-and-place agent stacking plates with an electromagnet from a
# 160 x 32 panoramic camera (App. C), with its 14 keyframes.
trl_train:
  task: pick_and_place
  workers: 2
  variant: trl
  keyframes: shipped
  record_topics: [/trl/curriculum_node/phase_status, /trl/policy_node/stats, /trl/worker0/sim_node/image_raw]
  max_minutes: 1440.0
  eval_episodes: 20
/**/sim_node:
  ros__parameters:
    task: pick_and_place
    seed: 0
/**/curriculum_node:
  ros__parameters:
    phase_size: 20
    max_walk_steps: 20
    success_rollouts: 10
/**/policy_node:
  ros__parameters:
    eval_every_steps: 5000     # the task-start curve (task_start_eval.csv)
    eval_episodes: 10
    a3c:
      network: pick_and_place
      learning_rate: 0.0001
