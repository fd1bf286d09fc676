# What one environment's step returned within a trl_msgs/srv/StepBatch answer: the fields of a
# trl_msgs/srv/Step response, for one environment of a multi-environment driver.

# The view after the step.
Observation observation
# The reward terms of the step (`task` = r_f).
RewardTerms reward
# The episode ended in a terminal state of the MDP (goal reached, or failure): do not bootstrap.
bool terminated
# The episode was cut short by a time limit (max steps): bootstrap from `observation`.
bool truncated
