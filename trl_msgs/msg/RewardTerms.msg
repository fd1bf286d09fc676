# A reward broken down by term, so that the environment's reward and the tendency hint stay
# apart in logs and bags. Paper Eq. 3: r(s) = lambda * T(s) + r_f(s).

# Sum of `values`: the reward the learner optimises for this step.
float64 total

# Term names (e.g. "task" for r_f, the binary final-goal reward; "tendency" for lambda * T(s)) and their
# values, same length and order.
string[] names
float64[] values
