# One finished episode, labelled for training the tendency classifier T(O) (paper Sec. 4.1).

# Curriculum phase (1-based) in which the episode ran.
uint32 phase_index

# Start state the episode was reset to, and its id from SampleStart (0 if it was not sampled).
uint64 start_id
TaskState start_state

# True iff the episode reached the final goal (r_f = 1). Every observation of a successful episode
# is a positive example, every observation of a failed one a negative example.
bool success

# The observations of the episode in time order (first = after reset).
Observation[] observations
