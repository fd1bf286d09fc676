"""trl_sim's console entry points (setup.py): each node module is imported with a stop before the node exists
counted as a clean exit (trl_common.early_stop), then its main(args) runs."""
from trl_common.early_stop import main_of


def sim_node(args=None):
    return main_of('trl_sim.ros.sim_node')(args)
