"""Health report of the trl-ros stack: what `trl health` prints.

Each check returns a `Check`; nothing here exits or prints, so the CLI and the tests share it.
"""
import dataclasses
import importlib
import os
import time
from typing import Callable, List

TRL_PACKAGES = ('trl_msgs', 'trl_common', 'trl_sim', 'trl_learning', 'trl_tools', 'trl_driver_template')

# A small scene of primitives with shadows and multisampling off: the settings every trl_sim model uses.
_RENDER_PROBE_XML = """
<mujoco model="health_probe">
  <visual><quality shadowsize="0" offsamples="0"/></visual>
  <worldbody>
    <light name="sun" pos="0 0 3"/>
    <geom name="floor" type="plane" size="1 1 0.1" rgba="0.8 0.8 0.8 1"/>
    <body name="box" pos="0 0 0.2">
      <freejoint name="box_free"/><geom name="box_geom" type="box" size="0.1 0.1 0.1"/>
    </body>
    <camera name="probe_cam" pos="0 -1 0.6" xyaxes="1 0 0 0 0.5 1"/>
  </worldbody>
</mujoco>
"""


@dataclasses.dataclass
class Check:
    name: str
    ok: bool
    detail: str


def trl_msgs_interfaces() -> List[str]:
    """All interface names of trl_msgs as 'msg/Name' / 'srv/Name', read from the ament index."""
    from ament_index_python.packages import get_resource
    content, _ = get_resource('rosidl_interfaces', 'trl_msgs')
    names = []
    for line in content.splitlines():
        path = line.split(';')[0].strip()
        if path.endswith(('.msg', '.srv')):  # the index also lists the .idl files; keep one entry per type
            names.append(path.rsplit('.', 1)[0])
    return sorted(names)


def import_interface(name: str):
    """'msg/Action' -> trl_msgs.msg.Action"""
    kind, type_name = name.split('/')
    return getattr(importlib.import_module('trl_msgs.' + kind), type_name)


def check_ros() -> Check:
    import rclpy  # noqa: F401
    from rclpy.utilities import get_rmw_implementation_identifier
    distro = os.environ.get('ROS_DISTRO', '(unset)')
    rmw = get_rmw_implementation_identifier()
    discovery = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '(default: SUBNET)')
    return Check('ros', distro == 'jazzy', f'distro {distro}, rmw {rmw}, discovery {discovery}')


def check_packages() -> Check:
    for pkg in TRL_PACKAGES:
        importlib.import_module(pkg)
    names = trl_msgs_interfaces()
    for name in names:
        import_interface(name)
    return Check('trl packages', True, f'{", ".join(TRL_PACKAGES)} import; trl_msgs has {len(names)} '
                                       f'interfaces, all import')


def measure_render_fps(width: int = 64, height: int = 64, seconds: float = 0.5) -> float:
    import mujoco
    model = mujoco.MjModel.from_xml_string(_RENDER_PROBE_XML)
    data = mujoco.MjData(model)
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        mujoco.mj_forward(model, data)
        renderer.update_scene(data, camera='probe_cam')
        renderer.render()  # the first frame pays for context creation
        frames, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            mujoco.mj_step(model, data)
            renderer.update_scene(data, camera='probe_cam')
            renderer.render()
            frames += 1
        return frames / (time.perf_counter() - t0)


def check_mujoco() -> Check:
    import mujoco
    backend = os.environ.get('MUJOCO_GL', '(unset)')
    fps = measure_render_fps()
    return Check('mujoco', fps > 0, f'{mujoco.__version__}, MUJOCO_GL={backend}, 64x64 render {fps:,.0f} fps '
                                    f'(measured now, primitives, shadows off)')


def check_torch() -> Check:
    import torch
    return Check('torch', True, f'{torch.__version__}, {torch.get_num_threads()} intra-op threads, '
                                f'cuda {"available" if torch.cuda.is_available() else "not available"}')


CHECKS: List[Callable[[], Check]] = [check_ros, check_packages, check_mujoco, check_torch]


def run_checks(checks=None) -> List[Check]:
    results = []
    for check in checks or CHECKS:
        try:
            results.append(check())
        except Exception as exc:  # a failing check is reported, not raised: the report shows every problem
            results.append(Check(check.__name__.replace('check_', ''), False, f'{type(exc).__name__}: {exc}'))
    return results


def format_report(results: List[Check]) -> str:
    width = max(len(r.name) for r in results)
    lines = [f'{"ok " if r.ok else "FAIL"} {r.name:<{width}}  {r.detail}' for r in results]
    bad = sum(not r.ok for r in results)
    lines.append('healthy' if not bad else f'{bad} check(s) failed')
    return '\n'.join(lines)
