"""What the curriculum writes into its run folder, and reads back on a resume (no rclpy).

- curriculum.json: the resume point after every phase (atomic: a restarted node continues there). Format
  `trl-curriculum-resume/1`: status, phases_done, current (P_i as state-file entries), n_i, earlier_n,
  keyframes_used, failures, and while P_i is extended `extension` (trl_loop.ResumePoint.extension: the
  ExtensionProgress fields, its states as state-file entries; a file without it resumes with a new extension).
- phases.csv: one row per trained phase; phase_states.csv: the start states of every phase (the phase scatter);
- status.json: the latest status, written when the state or phase changes and at most once a second otherwise.
`RunLog` writes them (a RunLog without a folder writes nothing); `read_resume` and `resume_point` read the resume
file back, refusing a corrupt one with one line naming it.
"""
import csv
import dataclasses
import json
import pathlib
import threading
import time
from typing import Callable, List, Optional

import numpy as np

from trl_common.state_files import entry_from_state, state_from_entry
from trl_common.task_types import TaskState
from trl_learning.checkpoint import atomic_json_save
from trl_learning.phase_administrator import ExtensionProgress
from trl_learning.trl_loop import ResumePoint

RESUME_FORMAT = 'trl-curriculum-resume/1'
# train_env_steps / measure_env_steps: env steps of the episodes reported for the phase's tickets: its training
# (and the idle starts trained while its extension ran) / its extension's SuccessRate episodes (Alg. 2), since this
# start of the curriculum (CurriculumService.env_steps)
PHASE_COLUMNS = ['wall_time', 'phase_index', 'source', 'size', 'step_size', 'iterations', 'mastered',
                 'extension_status', 'candidates', 'too_hard', 'too_easy', 'train_env_steps', 'measure_env_steps']


def resume_to_dict(point: ResumePoint, status: str = 'training') -> dict:
    out = {'format': RESUME_FORMAT, 'status': status, 'phases_done': point.phases_done,
           'current': [entry_from_state(str(i), s) for i, s in enumerate(point.current)],
           'n_i': point.n_i, 'earlier_n': point.earlier_n, 'keyframes_used': point.keyframes_used,
           'failures': point.failures}
    e = point.extension
    if e is not None:
        out['extension'] = dict(dataclasses.asdict(e), new_states=[entry_from_state(str(i), s)
                                                                   for i, s in enumerate(e.new_states)],
                                easy_states=[entry_from_state(str(i), s) for i, s in enumerate(e.easy_states)])
    return out


def read_resume(path: pathlib.Path) -> Optional[dict]:
    """The resume file's content (None when there is none), its fields checked; ValueError naming the file."""
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
        if data.get('format') != RESUME_FORMAT:
            raise ValueError(f'not a {RESUME_FORMAT} file')
        _ = (int(data['phases_done']), list(data['current']), float(data['n_i']), list(data['earlier_n']),
             list(data['keyframes_used']), str(data['status']))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f'{path}: cannot resume from it: {exc}') from exc
    return data


def resume_point(data: dict, template: TaskState, fresh: Callable[[TaskState], TaskState]) -> ResumePoint:
    """A ResumePoint from `read_resume`'s dict: P_i's states completed from `template` (the driver's reset state)
    and made start states by `fresh` (episode counters zeroed)."""
    def states(entries):
        return [fresh(state_from_entry(e, template, 'curriculum.json')) for e in entries]
    extension = None
    if data.get('extension') is not None:
        e = data['extension']
        try:
            extension = ExtensionProgress(
                int(e['step_size']), int(e['x']), states(e['new_states']), states(e['easy_states']),
                [float(v) for v in e['easy_rates']],
                *(int(e[k]) for k in ('candidates', 'too_hard', 'too_easy', 'duplicates', 'run_hard', 'run_easy')),
                int(e.get('since_adapt', 0)))  # absent from a file written before walk_adaptation
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f'curriculum.json: its extension under way is corrupt ({exc})') from exc
        if len(extension.easy_rates) != len(extension.easy_states):
            raise ValueError('curriculum.json: its extension under way has easy_rates and easy_states of '
                             'different lengths')
    return ResumePoint(int(data['phases_done']), states(data['current']),
                       float(data['n_i']), [float(v) for v in data['earlier_n']],
                       [int(v) for v in data['keyframes_used']], int(data.get('failures', 0)), extension)


def progress_towards_start(env, states) -> float:
    """1 - (distance from P_i's closest state to the task start) / (distance from the goal to it), in state-vector
    space, clipped to [0, 1]: a rough gauge for the launcher's ETA (the curriculum cannot know how many phases
    are left), not part of the algorithm."""
    starts = np.stack([env.state_vector(s) for s in env.task_start_states()])

    def closest(vectors):
        return float(min(np.linalg.norm(starts - v, axis=1).min() for v in vectors))
    full = closest([env.state_vector(env.goal_state())])
    if full <= 0:
        return 1.0
    return float(np.clip(1.0 - closest([env.state_vector(s) for s in states]) / full, 0.0, 1.0))


class RunLog:
    """The curriculum's files in `run_dir` (None: nothing is written). Thread-safe: the loop thread and the
    service handlers both report."""

    def __init__(self, run_dir: Optional[pathlib.Path], status_every_s: float = 1.0):
        self.run_dir, self.status_every_s = run_dir, status_every_s
        self.progress = 0.0  # how far the phases have come from the goal towards the task start, 0..1
        self._lock = threading.Lock()
        self._last_write = 0.0
        self._last_state = None

    def status(self, status) -> bool:
        """status.json from a CurriculumService status, when its state or phase changed or status_every_s has
        passed; returns whether it wrote."""
        with self._lock:
            now = time.monotonic()
            changed = (status.state, status.phase_index) != self._last_state
            if self.run_dir is None or not (changed or now - self._last_write > self.status_every_s):
                return False
            self._last_write, self._last_state = now, (status.state, status.phase_index)
            atomic_json_save(dict(dataclasses.asdict(status), wall_time=time.time(), progress=self.progress),
                             self.run_dir / 'status.json')
            return True

    def _append(self, name: str, header: List[str], rows) -> None:
        """Rows appended under `header`; a file of an older header (a run resumed from before a column was added)
        is first rewritten under the new one, the new columns empty in its rows."""
        if self.run_dir is None:
            return
        path = self.run_dir / name
        with self._lock:
            new = not path.exists()
            if not new:
                with open(path, newline='') as f:
                    old = list(csv.reader(f))
                if old and old[0] != header and set(old[0]) <= set(header):
                    index = {column: k for k, column in enumerate(old[0])}
                    with open(path, 'w', newline='') as f:
                        csv.writer(f).writerows([header] + [[row[index[c]] if c in index and index[c] < len(row)
                                                             else '' for c in header] for row in old[1:]])
            with open(path, 'a', newline='') as f:
                writer = csv.writer(f)
                if new:
                    writer.writerow(header)
                writer.writerows(rows)

    def phase_start(self, start, env) -> None:
        """phase_states.csv rows of a PhaseStart (every start state, as the env's state vector), and the ETA
        gauge."""
        self.progress = progress_towards_start(env, start.states)
        self._append('phase_states.csv', ['phase_index', 'source', 'slot'] + env.vector_names(start.states[0]),
                     [[start.index, start.source, i] + [f'{v:.6g}' for v in env.state_vector(s)]
                      for i, s in enumerate(start.states)])

    def phase(self, record, env_steps=(0, 0)) -> None:
        """phases.csv's row of a PhaseRecord; `env_steps`: (training, measuring) of its tickets."""
        ext = record.extension
        self._append('phases.csv', PHASE_COLUMNS,
                     [[f'{time.time():.3f}', record.index, record.source, record.size, record.step_size,
                       record.iterations, int(record.mastered), ext.status if ext else '',
                       ext.candidates if ext else 0, ext.too_hard if ext else 0, ext.too_easy if ext else 0,
                       *env_steps]])

    def resume(self, point: ResumePoint, status: str = 'training') -> None:
        """curriculum.json (atomic)."""
        if self.run_dir is not None:
            atomic_json_save(resume_to_dict(point, status), self.run_dir / 'curriculum.json')

    def failed(self) -> None:
        """curriculum.json's status set to 'failed' (its resume point as it was: a resume begins there again), so
        that the file does not say 'training' of a curriculum that ended; nothing when there is none yet."""
        path = None if self.run_dir is None else self.run_dir / 'curriculum.json'
        if path is not None and path.is_file():
            data = json.loads(path.read_text())
            atomic_json_save(dict(data, status='failed'), path)
