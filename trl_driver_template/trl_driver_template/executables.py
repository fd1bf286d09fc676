"""trl_driver_template's console entry point (setup.py): the driver module is imported with a stop before the node
exists counted as a clean exit (trl_common.early_stop), then its main(args) runs."""
from trl_common.early_stop import main_of


def grid_driver(args=None):
    return main_of('trl_driver_template.ros.grid_driver')(args)
