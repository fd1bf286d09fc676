# State of the reverse curriculum (paper Alg. 1-3), published on a transient-local topic so that a
# late subscriber gets the latest status.

# header.stamp: when this status was published (wall time of the curriculum node).
std_msgs/Header header

# 1-based index i of the current phase P_i.
uint32 phase_index

# K: number of start states in each phase.
uint32 k

# x_i: random-walk steps (paper Eq. 4) used to generate the current phase from the previous one
# (0 for the first phase, which is sampled near the goal).
uint32 step_size

# N_i: training iterations (episodes) spent in the current phase so far.
uint64 iterations

# Fraction of the current phase's start states from which the policy's latest episode succeeded
# (the phase is mastered at >= mastery_threshold, paper: 0.8).
float64 success_rate

# How many times the curriculum jumped to a keyframe's nearby set (paper Alg. 3).
uint32 keyframe_jumps

# Remaining keyframe sets not yet jumped to.
uint32 keyframes_left

# ReportOutcome requests refused because their start_id was never handed out or was reported already
# (made-up or repeated outcomes cannot fake mastery; stale ones of an earlier start set are not counted here).
uint64 refused_outcomes

# One of: "waiting" (no phase yet), "training" (P_i is trained), "extending" (P_{i+1} is being made),
# "final" (P_i met the task start: training from the task start until it is mastered), "done", "failed"
# (a budget ran out or a driver refused; `message` says which).
string state
string message
