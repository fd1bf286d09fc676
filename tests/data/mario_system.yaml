# The Mario system test's task: 1-1 with short episodes (60 steps) and a small step budget, so that a training
# through the whole suite (curriculum from the shipped goal, hints, snapshots through every node, the
# completion degree on the task-start curve) runs in well under a minute. It does not learn the level.
trl_train:
  task: mario
  workers: 1
  variant: trl
  keyframes: shipped
  record_topics: [/trl/curriculum_node/phase_status, /trl/policy_node/stats]
  max_minutes: 4.0
  eval_episodes: 2
/**/sim_node:
  ros__parameters:
    task: mario
    max_steps: 60
/**/tendency_node:
  ros__parameters:
    epochs: 2
/**/curriculum_node:
  ros__parameters:
    phase_size: 4
    max_walk_steps: 4
    success_rollouts: 3
    phase_episode_budget: 200
/**/policy_node:
  ros__parameters:
    eval_every_steps: 300
    eval_episodes: 2
    checkpoint_every_steps: 5000
    progress_extra: x
    progress_from: 2.5
    progress_to: 197.5625
    a3c:
      network: mario
      learning_rate: 0.0001
