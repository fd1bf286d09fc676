"""trl_learning's console entry points (setup.py): each node module is imported with a stop before the node exists
counted as a clean exit (trl_common.early_stop), then its main(args) runs."""
from trl_common.early_stop import main_of


def tendency_node(args=None):
    return main_of('trl_learning.ros.tendency_node')(args)


def policy_node(args=None):
    return main_of('trl_learning.ros.policy_node')(args)


def curriculum_node(args=None):
    return main_of('trl_learning.ros.curriculum_node')(args)
