"""The curriculum's run-folder files without ROS: the resume point's round trip and its refusals, phases.csv and
phase_states.csv rows, status.json's throttling, the ETA gauge, and a keyframe checked against the driver's states."""
import csv
import json

import pytest

from trl_learning.curriculum_files import (PHASE_COLUMNS, RESUME_FORMAT, RunLog, read_resume, resume_point,
                                           resume_to_dict)
from trl_learning.curriculum_service import CurriculumService
from trl_learning.driver_env import DriverCurriculumEnv, TaskDriver
from trl_learning.trl_loop import PhaseRecord, PhaseStart, ResumePoint
from trl_common.task_types import TaskState
from trl_sim.goals import goal_state
from trl_sim.maze import Maze


def _env():
    maze = Maze(7, max_steps=100, layout_seed=3)
    return DriverCurriculumEnv(TaskDriver(maze), goal_state(maze)), maze


def test_the_resume_point_round_trips_and_a_corrupt_file_is_named(tmp_path):
    env, maze = _env()
    states = [maze.cell_state(5, 3), maze.cell_state(6, 3)]
    point = ResumePoint(3, states, 17.0, [4.0, 9.0], [1], failures=2)
    RunLog(tmp_path).resume(point)
    data = read_resume(tmp_path / 'curriculum.json')
    assert data['format'] == RESUME_FORMAT and data['status'] == 'training'
    back = resume_point(data, env.task_start_states()[0], env.fresh)
    assert (back.phases_done, back.n_i, back.earlier_n, back.keyframes_used, back.failures) == (3, 17.0, [4.0, 9.0],
                                                                                                [1], 2)
    assert [s.extra_values[:2] for s in back.current] == [[5.0, 3.0], [6.0, 3.0]]
    assert resume_to_dict(point, 'done')['status'] == 'done'
    assert read_resume(tmp_path / 'none.json') is None
    (tmp_path / 'bad.json').write_text('{"format": "trl-curriculum-resume/1", "status": ')
    with pytest.raises(ValueError, match=r'bad.json: cannot resume from it'):
        read_resume(tmp_path / 'bad.json')
    (tmp_path / 'other.json').write_text(json.dumps(dict(resume_to_dict(point), format='x/1')))
    with pytest.raises(ValueError, match='not a trl-curriculum-resume/1 file'):
        read_resume(tmp_path / 'other.json')
    (tmp_path / 'short.json').write_text(json.dumps({k: v for k, v in resume_to_dict(point).items() if k != 'n_i'}))
    with pytest.raises(ValueError, match="short.json: cannot resume from it: 'n_i'"):
        read_resume(tmp_path / 'short.json')


def test_an_extension_under_way_round_trips_and_a_corrupt_one_is_refused(tmp_path):
    from trl_learning.phase_administrator import ExtensionProgress
    env, maze = _env()
    progress = ExtensionProgress(4, 8, [maze.cell_state(5, 3)], [maze.cell_state(6, 3), maze.cell_state(6, 4)],
                                 [1.0, 0.9], candidates=23, too_hard=2, too_easy=20, duplicates=3, run_hard=1,
                                 run_easy=6)
    RunLog(tmp_path).resume(ResumePoint(3, [maze.cell_state(5, 4)], 17.0, [4.0], [], extension=progress))
    data = read_resume(tmp_path / 'curriculum.json')
    back = resume_point(data, env.task_start_states()[0], env.fresh).extension
    assert [s.extra_values[:2] for s in back.new_states] == [[5.0, 3.0]]
    assert [s.extra_values[:2] for s in back.easy_states] == [[6.0, 3.0], [6.0, 4.0]]
    assert (back.step_size, back.x, back.easy_rates, back.candidates, back.too_hard, back.too_easy, back.duplicates,
            back.run_hard, back.run_easy) == (4, 8, [1.0, 0.9], 23, 2, 20, 3, 1, 6)
    assert resume_point(dict(data, extension=None), env.task_start_states()[0], env.fresh).extension is None
    short = dict(data, extension=dict(data['extension'], easy_rates=[1.0]))
    with pytest.raises(ValueError, match='easy_rates and easy_states of different lengths'):
        resume_point(short, env.task_start_states()[0], env.fresh)
    broken = dict(data, extension={k: v for k, v in data['extension'].items() if k != 'x'})
    with pytest.raises(ValueError, match="curriculum.json: its extension under way is corrupt \\('x'\\)"):
        resume_point(broken, env.task_start_states()[0], env.fresh)


def test_phase_rows_the_eta_gauge_and_nothing_without_a_folder(tmp_path):
    env, maze = _env()
    log = RunLog(tmp_path)
    near = [maze.cell_state(5, 3)]
    log.phase_start(PhaseStart(2, 'extension', 1, 1, 0, 0, near), env)
    log.phase(PhaseRecord(2, 'extension', 1, 1, 12, True, 1, 0, 0))
    log.phase(PhaseRecord(3, 'keyframe', 1, 0, 7, False, 1, 0, 0))
    rows = list(csv.DictReader(open(tmp_path / 'phases.csv')))
    assert [(r['phase_index'], r['source'], r['iterations'], r['mastered'], r['extension_status']) for r in rows] == \
        [('2', 'extension', '12', '1', ''), ('3', 'keyframe', '7', '0', '')]
    states = list(csv.reader(open(tmp_path / 'phase_states.csv')))
    assert states == [['phase_index', 'source', 'slot', 'row', 'col'], ['2', 'extension', '0', '5', '3']]
    # the goal is 6 rows from the start (0, 3); (5, 3) is 5: one sixth of the way
    assert log.progress == pytest.approx(1 / 6)
    RunLog(None).phase(PhaseRecord(1, 'goal', 1, 0, 1, True, 1, 0, 0))  # writes nothing, raises nothing


def test_a_phase_row_carries_its_env_steps_and_an_older_file_gets_the_new_columns(tmp_path):
    """phases.csv of a run made before the env-step columns (a resume of it): rewritten under the new header
    first, the old rows' new columns empty, so that every row has every column."""
    old = PHASE_COLUMNS[:-2]
    (tmp_path / 'phases.csv').write_text(','.join(old) + '\n' + '1.0,1,goal,20,0,24,1,,0,0,0\n')
    RunLog(tmp_path).phase(PhaseRecord(2, 'extension', 14, 10, 21, True, 14, 0, 0), (51_000, 430_000))
    rows = list(csv.DictReader(open(tmp_path / 'phases.csv')))
    assert list(rows[0]) == PHASE_COLUMNS
    assert [(r['phase_index'], r['train_env_steps'], r['measure_env_steps']) for r in rows] == \
        [('1', '', ''), ('2', '51000', '430000')]


def test_status_is_written_on_a_change_and_at_most_once_a_second_otherwise(tmp_path):
    service = CurriculumService(0.8, 100, 10)
    log = RunLog(tmp_path, status_every_s=60.0)
    assert log.status(service.status())          # the first one
    assert not log.status(service.status())      # same state and phase, within the interval
    service.finish('failed', 'stop')
    assert log.status(service.status())          # a new state: at once
    assert json.loads((tmp_path / 'status.json').read_text())['state'] == 'failed'


def test_a_keyframe_unlike_the_drivers_states_is_refused_naming_what_differs():
    env, maze = _env()
    template = env.task_start_states()[0]
    fresh = env.start_like(maze.cell_state(2, 3), template, 'keyframe 0')
    assert fresh.extra_values[2] == 0.0  # the episode counter starts at 0
    with pytest.raises(ValueError, match=r"keyframe 1: extras \['row', 'col'\], the driver's states have"):
        env.start_like(TaskState(extra_names=['row', 'col'], extra_values=[2.0, 3.0]), template, 'keyframe 1')
    with pytest.raises(ValueError, match='keyframe 2: state: 2 extra names but 1 values'):
        env.start_like(TaskState(extra_names=['row', 'col'], extra_values=[2.0]), template, 'keyframe 2')


def test_a_failed_curriculum_says_so_in_curriculum_json_and_keeps_its_resume_point(tmp_path):
    env, maze = _env()
    log = RunLog(tmp_path)
    log.failed()  # no file yet: nothing written
    assert not (tmp_path / 'curriculum.json').exists()
    log.resume(ResumePoint(2, [maze.cell_state(5, 3)], 6.0, [3.0], []))
    log.failed()
    data = read_resume(tmp_path / 'curriculum.json')
    assert data['status'] == 'failed' and data['phases_done'] == 2
    assert resume_point(data, env.task_start_states()[0], env.fresh).n_i == 6.0
    RunLog(None).failed()  # no run folder: nothing, no error
