"""`trl heatmap RUN`: the run's tendency classifier over a grid of states, through the real nodes.

It starts worker 0's sim node of the run (its task and seed) and a tendency node on the run's tendency.pt
(standalone: it follows no curriculum and trains nothing), places each state of the grid on the sim node
(~/set_state), takes the observation the sim node answers with, and asks ~/evaluate for P(success | O) and
T(O) in batches. What grid and figure: trl_tools.heatmap. Writes <run>/heatmap.csv and heatmap.png/.svg (or
--out)."""
import pathlib
from typing import List, Optional

import numpy as np

from trl_tools import heatmap, launch_plan

BATCH = 500  # observations per ~/evaluate request (the node's max_request_observations is 10,000)
NS = '/trl_heatmap'  # its own nodes' namespace: a training on the same domain keeps its /trl names


def _panels(cfg, grid: List[str], fix: List[str], n: int, height: Optional[float], at: Optional[str] = None):
    """The run's task (made here, as its sim node makes it) and the panels to evaluate."""
    from trl_tools.train import _make_task
    task = _make_task(cfg)
    task.reset(seed=0)
    template = task.get_state()
    axes = [heatmap.parse_axis(g) for g in grid]
    fixed = dict(heatmap.parse_fix(f) for f in fix)
    if task.name.startswith('mario'):
        if axes or fixed or height is not None:
            raise ValueError('--grid / --fix / --height: a Mario heat map is every open tile of one screen; '
                             'choose the screen with --at')
        states = task.shipped_states()
        name = at or 'start'
        if name not in states:
            raise ValueError(f'--at {name!r}: one of the shipped states {list(states)}')
        task.set_state(states[name])
        return task, [heatmap.mario_panel(task.placements(), task.get_state(), f'{task.level}: the screen of {name}')]
    if at is not None:
        raise ValueError(f'--at: picks the screen of a Mario heat map; {task.name} has none')
    if hasattr(task, 'grid'):  # a maze
        if axes or fixed:
            raise ValueError('--grid / --fix: a maze\'s heat map is every free cell (nothing to choose)')
        return task, [heatmap.maze_panel(task.grid, template)]
    ranges = heatmap.joint_ranges(task.model)
    if task.name == 'conveyance' and not fixed:
        return task, heatmap.conveyance_panels(template, ranges, n, height, axes)
    if not axes:
        raise ValueError(f'{task.name}: give --grid NAME=LO:HI:N (one or two of its joints: '
                         f'{", ".join(template.joint_names)})')
    heatmap.check_axes(axes, template, ranges)
    for name, value in fixed.items():
        heatmap.check_axes([heatmap.Axis(name, value, value + 1e-9, 2)], template, ranges)
    return task, [heatmap.axes_panel(', '.join(f'{k} = {v:g}' for k, v in fixed.items()) or task.name, axes,
                                     template, fixed)]


def _evaluate(link, ns: str, panels):
    """Each panel's (probabilities, hints), every state placed on the sim node and its observation evaluated."""
    from trl_common.ros import convert
    from trl_common.ros.driver_client import DriverClient
    from trl_msgs.srv import EvaluateTendency
    driver = DriverClient(link, f'{ns}/sim_node')
    driver.reset()
    results = []
    for panel in panels:
        observations = [driver.set_state(convert.state_to_msg(s)).observation for s in panel.states]
        probs, hints = [], []
        for i in range(0, len(observations), BATCH):
            r = link.call(EvaluateTendency, f'{ns}/tendency_node/evaluate',
                          EvaluateTendency.Request(observations=observations[i:i + BATCH]))
            if not r.success:
                raise ValueError(f'{ns}/tendency_node/evaluate refused: {r.message}')
            probs += list(r.probabilities)
            hints += list(r.hints)
        results.append((np.asarray(probs), np.asarray(hints)))
    return results


def run_heatmap(run: str, grid=(), fix=(), n: int = 25, height: Optional[float] = None,
                out: Optional[str] = None, at: Optional[str] = None) -> List[pathlib.Path]:
    """ValueError for bad input (naming it); RuntimeError (ServiceError) when a node does not answer."""
    from trl_common.ros.service_link import ServiceLink
    from trl_tools.supervisor import Supervisor
    run_dir = pathlib.Path(run)
    if not run_dir.is_dir():
        raise ValueError(f'{run_dir}: no such run folder')
    cfg = launch_plan.read_run_config(run_dir)
    if not (run_dir / 'tendency.pt').is_file():
        raise ValueError(f'{run_dir / "tendency.pt"}: missing; only variant trl trains a tendency classifier')
    if launch_plan.external(cfg):
        raise ValueError(f'{run_dir}: a run on external drivers; the heat map sets states on a sim node of the '
                         f'run\'s task')
    _, panels = _panels(cfg, list(grid), list(fix), n, height, at)
    sup = Supervisor(run_dir, launch_plan.write_session_params(cfg, run_dir))
    link = None
    try:
        sup.start(launch_plan.NodeLaunch('heatmap_sim', 'trl_sim', 'sim_node', NS,
                                         ['-p', 'clock:=false', '-p', 'tf:=false']))
        sup.start(launch_plan.NodeLaunch('heatmap_tendency', 'trl_learning', 'tendency_node', NS,
                                         ['-p', "curriculum:=''", '-p', f'task_spec:={NS}/sim_node/task_spec']))
        link = ServiceLink('trl_heatmap', timeout_s=60.0)
        results = _evaluate(link, NS, panels)
    finally:
        if link is not None:
            link.close()
        sup.stop_all()
    base = pathlib.Path(out) if out else run_dir / 'heatmap.png'
    heatmap.write_csv(base.with_suffix('.csv'), panels, results)
    names = [a.name for a in panels[0].axes]
    points = heatmap.phase_points(run_dir, names[0], names[1] if len(names) > 1 else None)
    written = heatmap.draw(base, panels, [h for _, h in results], points,
                           f'{cfg.name}: tendency hint T(O) of {run_dir.name}')
    return [base.with_suffix('.csv')] + written
