# Rough key states that shrink the curriculum's search space (paper Sec. 4.3, Alg. 3).

# header.frame_id: the fixed frame of the keyframes' object poses; header.stamp: when the set was made.
std_msgs/Header header

# Optional human-readable names, same length as `keyframes` or empty.
string[] names

# The key states s_k1 .. s_kn, in any order.
TaskState[] keyframes
