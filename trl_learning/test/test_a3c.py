"""A3C: the update lowers the loss on a fixed batch, LSTM state resets per episode, checkpoints are exact and
crash-safe, and a seeded run learns a small maze from its start."""
import copy

import numpy as np
import pytest
import torch

from trl_learning.a3c import A3C, A3CConfig, FixedStartSet, SharedAdam, Worker
from trl_learning.checkpoint import load_checkpoint, save_checkpoint
from trl_learning.start_tickets import StartTicket
from trl_sim.maze import Maze, MazeFactory

SHAPE = (5, 9, 9)


def _worker(cfg=None, maze=None, **kw):
    cfg = cfg or A3CConfig(workers=1, learning_rate=1e-3, **kw)
    a3c = A3C(cfg, SHAPE, 4)
    return a3c, Worker(0, cfg, a3c.model, a3c.optimizer, maze or Maze(7, 100, layout_seed=3))


def test_update_lowers_the_loss_on_a_fixed_batch():
    a3c, w = _worker()
    w.local = a3c.model  # learn straight into the shared model, so the loss is measured on what was updated
    torch.manual_seed(0)
    rollout = w.rollout()
    rewards = w.rewards(rollout)
    rewards[-1] = 1.0  # a reward to chase, so the critic has something to fit
    losses = []
    for _ in range(30):
        loss = w.loss(rollout, rewards)
        losses.append(float(loss.detach()))
        w.apply(loss)
    assert losses[-1] < 0.5 * losses[0], losses


def test_lstm_state_resets_at_episode_start_and_carries_within_it():
    _, w = _worker(maze=Maze(7, max_steps=25, layout_seed=3), t_max=10)
    w.run_update()                                    # steps 1-10 of episode 1
    carried = [s.clone() for s in w.lstm_state]
    assert any(s.abs().sum() > 0 for s in carried)
    r = w.rollout()                                   # steps 11-20 start from the carried state
    assert all(torch.equal(a, b) for a, b in zip(r.initial_state, carried))
    w.obs = None                                      # as after an episode end
    r = w.rollout()
    assert all(s.abs().sum() == 0 for s in r.initial_state)


def test_episode_outcome_reports_truncation_as_failure():
    _, w = _worker(maze=Maze(7, max_steps=5, layout_seed=3), t_max=20)
    outcome = w.run_update()
    assert outcome is not None and not outcome.success and outcome.steps == 5 and w.obs is None


def test_starts_come_from_the_start_source():
    maze = Maze(7, 100, layout_seed=3)
    cfg = A3CConfig(workers=1)
    a3c = A3C(cfg, SHAPE, 4)
    start = maze.cell_state(6, 2)
    w = Worker(0, cfg, a3c.model, a3c.optimizer, maze, start_source=FixedStartSet([start]))
    w.begin_episode()
    assert w.start_id == 1 and maze.get_state().extra_values[:2] == [6.0, 2.0]


class LimitedStarts:
    """A start source whose starts carry their own step limit (as a candidate's curriculum tickets do)."""

    def __init__(self, start, limit):
        self.start, self.limit, self.asked = start, limit, 0

    def sample(self, rng):
        self.asked += 1
        return StartTicket(7, self.start, max_steps=self.limit)


@pytest.mark.parametrize('limit,steps', [(7, 7), (0, 60), (500, 60)])
def test_a_start_with_its_own_step_limit_is_truncated_there_and_fails(limit, steps):
    """The task's limit is 60; a start's own limit below it ends the episode there (truncated: a time limit,
    bootstrapped), reported as a failure; 0 or a limit above the task's changes nothing."""
    maze = Maze(7, 60, layout_seed=3)
    cfg = A3CConfig(workers=1, t_max=5)
    a3c = A3C(cfg, SHAPE, 4)
    source = LimitedStarts(maze.cell_state(0, 6), limit)  # >= 9 steps from the exit (6, 3): 7 cannot reach it
    w = Worker(0, cfg, a3c.model, a3c.optimizer, maze, start_source=source)
    torch.manual_seed(1)
    outcome, rollouts = None, []
    while outcome is None:
        r = w.rollout()
        rollouts.append(r)
        outcome = w.finish_rollout(r, np.array(r.task_rewards))
    if outcome.steps < 60 and limit != 7:
        pytest.skip('the policy found the exit by chance')
    assert source.asked == 1 and outcome.start_id == 7
    assert outcome.steps == steps and not outcome.success
    assert rollouts[-1].truncated and not rollouts[-1].terminated
    assert sum(len(r.actions) for r in rollouts) == steps


def _train_a_little(a3c, w, n=3):
    for _ in range(n):
        w.run_update()
    a3c.global_steps += w.total_steps


def test_checkpoint_round_trip_gives_identical_outputs_and_optimizer_state(tmp_path):
    a3c, w = _worker()
    _train_a_little(a3c, w)
    path = save_checkpoint(tmp_path / 'ckpt.pt', a3c, extra={'phase': 3})
    other = A3C(A3CConfig(workers=1, seed=99), SHAPE, 4)
    assert load_checkpoint(path, other) == {'phase': 3}
    x = torch.rand(2, *SHAPE)
    for a, b in zip(a3c.model(x)[:2], other.model(x)[:2]):
        assert torch.equal(a, b)
    sa, sb = a3c.optimizer.state_dict()['state'], other.optimizer.state_dict()['state']
    assert sa.keys() == sb.keys()
    assert all(torch.equal(sa[k][f], sb[k][f]) for k in sa for f in ('step', 'exp_avg', 'exp_avg_sq'))
    assert other.global_steps == a3c.global_steps > 0


def test_resumed_run_continues_its_counters_and_rng(tmp_path):
    a3c, w = _worker()
    _train_a_little(a3c, w)
    save_checkpoint(tmp_path / 'c.pt', a3c)
    expected = torch.rand(3)
    resumed = A3C(A3CConfig(workers=1), SHAPE, 4)
    load_checkpoint(tmp_path / 'c.pt', resumed)
    assert torch.equal(torch.rand(3), expected)       # torch RNG continues where it was saved
    steps = resumed.global_steps
    resumed.train(MazeFactory(7, 20, layout_seed=3), 40)
    assert resumed.global_steps >= steps + 40


def test_corrupt_truncated_and_foreign_checkpoints_name_the_file(tmp_path):
    a3c, _ = _worker()
    good = save_checkpoint(tmp_path / 'good.pt', a3c)
    truncated = tmp_path / 'truncated.pt'
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    garbage = tmp_path / 'garbage.pt'
    garbage.write_bytes(b'not a checkpoint at all')
    for path in (truncated, garbage):
        with pytest.raises(ValueError, match=f'{path.name}: not a readable checkpoint'):
            load_checkpoint(path, a3c)
    other_shape = A3C(A3CConfig(workers=1), (5, 11, 11), 4)
    with pytest.raises(ValueError, match=r'input shape \[5, 9, 9\].*input shape \[5, 11, 11\]'):
        load_checkpoint(good, other_shape)
    with pytest.raises(FileNotFoundError, match='missing.pt: no such checkpoint'):
        load_checkpoint(tmp_path / 'missing.pt', a3c)


def test_a_failed_save_never_overwrites_the_previous_checkpoint(tmp_path, monkeypatch):
    a3c, w = _worker()
    path = save_checkpoint(tmp_path / 'c.pt', a3c)
    before = path.read_bytes()
    _train_a_little(a3c, w)

    def disk_full(obj, f, *a, **k):
        f.write(b'half a checkpoint')
        raise OSError(28, 'No space left on device')
    monkeypatch.setattr(torch, 'save', disk_full)
    with pytest.raises(OSError, match='No space left'):
        save_checkpoint(path, a3c)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ['c.pt']  # no temporary file left behind
    monkeypatch.undo()
    load_checkpoint(path, copy.deepcopy(a3c))


def test_bad_config_names_the_parameter():
    with pytest.raises(ValueError, match=r'A3CConfig.gamma = 1.5: must be in \[0, 1\]'):
        A3CConfig(gamma=1.5).validate()
    with pytest.raises(ValueError, match='t_max'):
        A3CConfig(t_max=0).validate()


def test_a_worker_error_reaches_the_caller():
    a3c = A3C(A3CConfig(workers=1), (5, 11, 11), 4)  # the maze gives 9 x 9 views: the network refuses them
    with pytest.raises(RuntimeError, match=r'worker 0: ValueError: ActorCritic: observation batch of shape'):
        a3c.train(MazeFactory(7, 20, layout_seed=3), 10)


@pytest.mark.slow
def test_seeded_run_learns_a_small_maze_from_its_start():
    """7 x 7 maze (layout seed 3: shortest path 12 steps; a uniform random policy succeeds ~17 % of the time
    within 100 steps). Two Hogwild workers are not bit-for-bit reproducible, so the budget is generous: train in
    10k-step chunks until the last 50 episodes succeed >= 80 % of the time, at most 60k steps (seen: 20-30k)."""
    a3c = A3C(A3CConfig(workers=2, learning_rate=1e-3, seed=0), SHAPE, 4)
    outcomes, rate, length = [], 0.0, float('inf')
    while a3c.global_steps < 60_000:
        outcomes += a3c.train(MazeFactory(7, 100, layout_seed=3), 10_000, timeout_s=600)
        last = outcomes[-50:]
        rate = np.mean([o.success for o in last])
        length = np.mean([o.steps for o in last if o.success]) if any(o.success for o in last) else length
        if rate >= 0.8 and length < 36:  # succeeds, and by a learned way (< 3x the shortest path)
            break
    assert rate >= 0.8 and length < 36, \
        f'last 50 episodes: success {rate:.2f}, mean successful length {length:.1f}, after {a3c.global_steps} steps'


class RecordingLock:
    def __init__(self):
        self.held, self.entered = False, 0

    def __enter__(self):
        assert not self.held
        self.held, self.entered = True, self.entered + 1

    def __exit__(self, *exc):
        self.held = False


def test_shared_adam_steps_behind_its_lock_and_the_lock_travels_with_it():
    import pickle
    model = torch.nn.Linear(3, 1)
    lock = RecordingLock()
    opt = SharedAdam(model.parameters(), lr=0.1, lock=lock)
    model(torch.ones(1, 3)).sum().backward()
    before = model.weight.detach().clone()
    opt.step()
    assert lock.entered == 1 and not lock.held and not torch.equal(before, model.weight)
    copy = pickle.loads(pickle.dumps(opt))  # what a worker process gets (Optimizer.__getstate__ drops the rest)
    assert isinstance(copy.lock, RecordingLock) and SharedAdam(model.parameters(), lr=0.1).lock is None


def test_a3c_trains_with_the_optimizer_lock():
    a3c = A3C(A3CConfig(workers=2, t_max=10, seed=0, optimizer_lock=True), (5, 9, 9), 4)
    assert a3c.optimizer.lock is not None
    outcomes = a3c.train(MazeFactory(7, 30, layout_seed=3), 400, timeout_s=300)
    assert a3c.global_steps >= 400 and outcomes
