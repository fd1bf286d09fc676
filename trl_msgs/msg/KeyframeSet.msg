# Rough key states that shrink the curriculum's search space (paper Sec. 4.3, Alg. 3).

std_msgs/Header header

# Optional human-readable names, same length as `keyframes` or empty.
string[] names

# The key states s_k1 .. s_kn, in any order.
TaskState[] keyframes
