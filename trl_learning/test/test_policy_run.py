"""A policy training run in its folder without ROS (trl_learning.policy_run), on the real A3C and Maze: one
training with a checkpoint every checkpoint_every_steps while the workers train on (no episode cut short),
metrics.csv per episode, a resume that counts on (never backwards), a save however the run ends, and eval.json
from the checkpoint."""
import json
import logging

import pytest

from trl_learning.a3c import A3C, A3CConfig
from trl_learning.policy_run import PolicyRun, evaluate_checkpoint
from trl_learning.training_stats import read_metrics
from trl_sim.maze import Maze, MazeFactory

SHAPE, LOG = (5, 9, 9), logging.getLogger('test')


def _a3c():
    return A3C(A3CConfig(workers=1, seed=0), SHAPE, 4)


def _trainer(a3c, run, factory=None):
    return lambda steps, checkpoint: a3c.train(factory or MazeFactory(7, 20, layout_seed=3), steps,
                                               outcome_sink=run.on_outcome, checkpoint=checkpoint)


def test_checkpoints_metrics_and_a_resume_that_counts_on(tmp_path):
    a3c = _a3c()
    run = PolicyRun(a3c, tmp_path, 'plain', 10, LOG)
    saves = []
    original = run.save
    run.save = lambda: (saves.append(a3c.global_steps), original())
    run.train(_trainer(a3c, run), checkpoint_every_steps=100, max_env_steps=250)
    assert a3c.global_steps >= 250 and len(saves) >= 2 + 1  # at 100 and 200 while training, and at the end
    assert saves == sorted(saves) and saves[0] >= 100
    rows = read_metrics(tmp_path / 'metrics.csv')
    assert rows and rows[-1]['env_steps'] <= a3c.global_steps and run.stats.snapshot(0.0).episodes == len(rows)

    # killed after its last checkpoint: metrics.csv counts more steps than policy.pt
    with open(tmp_path / 'metrics.csv', 'a') as f:
        last = dict(rows[-1], env_steps=a3c.global_steps + 500)
        f.write(','.join(str(last[k]) for k in rows[-1]) + '\n')
    resumed = _a3c()
    PolicyRun(resumed, tmp_path, 'plain', 10, LOG)
    assert resumed.global_steps == a3c.global_steps + 500  # counts on from metrics.csv, the weights from policy.pt


def test_a_run_that_fails_still_saves_and_eval_writes_its_file(tmp_path):
    a3c = _a3c()
    run = PolicyRun(a3c, tmp_path, 'plain', 10, LOG)

    def train(steps, checkpoint):
        _trainer(a3c, run)(200, checkpoint)
        raise RuntimeError('worker 0: the driver is gone')
    with pytest.raises(RuntimeError, match='the driver is gone'):
        run.train(train, checkpoint_every_steps=50)
    assert (tmp_path / 'policy.pt').is_file()
    result = evaluate_checkpoint(_a3c(), Maze(7, max_steps=20, layout_seed=3), tmp_path, 3)
    assert result['episodes'] == 3 and result['env_steps_trained'] == a3c.global_steps
    assert json.loads((tmp_path / 'eval.json').read_text())['episodes'] == 3
    # an evaluation cut short (a Ctrl-C) writes no file: one with fewer episodes would pass for a whole one
    asked = iter([False, True])
    cut = evaluate_checkpoint(_a3c(), Maze(7, max_steps=20, layout_seed=3), tmp_path, 3, lambda: next(asked),
                              out_name='eval-other.json')
    assert cut['episodes'] == 1 and cut['complete'] is False and not (tmp_path / 'eval-other.json').exists()
    evaluate_checkpoint(_a3c(), Maze(7, max_steps=20, layout_seed=3), tmp_path, 2, out_name='eval-other.json')
    assert json.loads((tmp_path / 'eval-other.json').read_text())['episodes'] == 2
    (tmp_path / 'policy.pt').write_bytes(b'garbage')
    with pytest.raises(ValueError, match='policy.pt'):
        PolicyRun(_a3c(), tmp_path, 'plain', 10, LOG)


class LongEpisodes:
    """Picklable env factory: maze7 with 60-step episodes that the untrained policy rarely ends early; each env
    made is counted in a file (the workers are processes)."""

    def __init__(self, path):
        self.path = path

    def __call__(self, lane):
        with open(self.path, 'a') as f:
            f.write('env\n')
        return Maze(7, max_steps=60, layout_seed=3)


def test_checkpoints_do_not_stop_the_workers_or_cut_their_episodes(tmp_path):
    """checkpoint_every_steps 25 against 60-step episodes: the checkpoints come while the one worker trains on
    (its environment is made once), and every episode in metrics.csv ran to its end or its 60-step limit, as
    many as the steps allow. Trained in chunks of 25 steps, each chunk's end stopped the worker: no episode of
    60 steps could finish, and every chunk made the environment anew."""
    a3c = _a3c()
    run = PolicyRun(a3c, tmp_path, 'plain', 10, LOG)
    saves = []
    original = run.save
    run.save = lambda: (saves.append(a3c.global_steps), original())
    made = tmp_path / 'made.txt'
    run.train(_trainer(a3c, run, LongEpisodes(str(made))), checkpoint_every_steps=25, max_env_steps=400)
    assert len(made.read_text().split()) == 1
    during = saves[:-1]  # the last save is the end's
    # one save per mark passed (a count that jumps past two marks between two looks saves once)
    assert len(during) >= 5 and all(a // 25 < b // 25 for a, b in zip(during, during[1:])), saves
    rows = read_metrics(tmp_path / 'metrics.csv')
    assert sum(r['steps'] for r in rows) >= 400 - 60 and len(rows) >= 400 // 60
