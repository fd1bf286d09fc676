"""trl_learning's ROS layer: the policy, tendency and curriculum nodes, and the service clients they use (workers:
WorkerLink with retries, the service-backed environment; state_driver: the curriculum's StateDriver)."""
