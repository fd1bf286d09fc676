"""ros2 launch trl_tools trl_train.launch.py params_file:=<run>/params.session.yaml workers:=2 variant:=trl envs:=1

The node suite of `trl train` for a full ROS 2 Jazzy install (launch and launch_ros are not on PyPI, so the
`trl train` launcher starts the same processes itself there). Make the params file first, e.g. with
`trl train maze7 --dry-run`, which writes <run>/params.yaml, params.session.yaml (its paths made absolute) and
goal.yaml and starts nothing, or write your own from trl_tools/config/<task>.yaml. Every node gets the same params
file; namespaces are those of trl_tools.launch_plan. envs:=E: each worker acts for E environments (the policy
node's a3c.envs_per_worker) and its sim node hosts them (-p envs:=E, /trl/worker<w>/sim_node/env<k>).
drivers:=external starts no sim node: the drivers (robots) are already running where the params file's policy
node sim_node_format and curriculum node driver say (`trl train CONFIG --drivers external --dry-run` makes such a
params file, with the goal recorded on the driver). variant:=plain_a3c, data_efficient, pbrs_demo or curiosity
starts no curriculum or tendency node (data_efficient and pbrs_demo read demonstration_dir from the params file:
`trl train --variant data_efficient --demonstrations FILE --dry-run` writes it).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _nodes(context):
    params = LaunchConfiguration('params_file').perform(context)
    workers = int(LaunchConfiguration('workers').perform(context))
    variant = LaunchConfiguration('variant').perform(context)
    envs = int(LaunchConfiguration('envs').perform(context))
    external = LaunchConfiguration('drivers').perform(context) == 'external'
    # as trl_tools.launch_plan.NO_CURRICULUM: plain A3C and the learning-from-demonstration baselines
    curriculum = variant not in ('plain_a3c', 'data_efficient', 'pbrs_demo', 'curiosity')
    # one /clock and one TF tree per graph: worker 0's sim node's (as trl_tools.launch_plan does)
    quiet = {'clock': False, 'tf': False}
    nodes = [] if external else [Node(package='trl_sim', executable='sim_node', namespace=f'/trl/worker{w}',
                                      parameters=[params, {'envs': envs, **(quiet if w else {})}], output='log')
                                 for w in range(workers)]
    if curriculum and not external:
        nodes.append(Node(package='trl_sim', executable='sim_node', namespace='/trl/curriculum',
                          parameters=[params, quiet], output='log'))
    if variant == 'trl':
        nodes.append(Node(package='trl_learning', executable='tendency_node', namespace='/trl',
                          parameters=[params], output='log'))
    if curriculum:
        nodes.append(Node(package='trl_learning', executable='curriculum_node', namespace='/trl',
                          parameters=[params, {'variant': variant}], output='log'))
    policy = {'variant': variant if curriculum else 'plain', 'a3c.workers': workers, 'a3c.envs_per_worker': envs}
    if not curriculum:
        policy['curriculum'] = ''
    if variant in ('data_efficient', 'pbrs_demo'):  # its demonstration_dir from the params file (trl train --dry-run)
        policy['baseline'] = variant
    if variant == 'curiosity':
        policy['a3c.curiosity'] = True
    nodes.append(Node(package='trl_learning', executable='policy_node', namespace='/trl',
                      parameters=[params, policy], output='screen'))
    return nodes


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('params_file',
                              description='a resolved params file (<run>/params.session.yaml: absolute paths)'),
        DeclareLaunchArgument('workers', default_value='2', description='A3C workers, one sim node each'),
        DeclareLaunchArgument('variant', default_value='trl',
                              description='trl, rcg, plain, plain_a3c, data_efficient, pbrs_demo or curiosity'),
        DeclareLaunchArgument('drivers', default_value='sim', description='sim (start sim nodes) or external '
                              '(drivers already running)'),
        DeclareLaunchArgument('envs', default_value='1', description='environments per worker (its sim node hosts '
                              'them)'),
        OpaqueFunction(function=_nodes),
    ])
