"""trl_tools' node entry point (setup.py): the recorder's module is imported with a stop before the node exists
counted as a clean exit (trl_common.early_stop), then its main(args) runs. The `trl` command line is not a node:
a Ctrl-C while it starts stays Python's KeyboardInterrupt."""
from trl_common.early_stop import main_of


def recorder(args=None):
    return main_of('trl_tools.ros.recorder')(args)
