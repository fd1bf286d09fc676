"""ICM, the curiosity baseline of the paper's Table 2 (trl_learning.curiosity), by its defining rule: the
intrinsic reward is the forward model's error, so it falls on transitions ICM has learned and stays high on
ones it has not; and its wiring into the A3C worker (the reward it adds, the loss it trains with)."""
import numpy as np
import pytest
import torch

from trl_learning.a3c import A3C, A3CConfig, Rollout, Worker, pull
from trl_learning.curiosity import ICM, CuriosityConstants, icm_loss, intrinsic_rewards
from trl_learning.networks import build_network, encode_observation
from trl_sim.maze import Maze

C = CuriosityConstants()


def _rollout(maze, cells, actions):
    """A rollout of maze transitions: from each cell, the action (moves the walls allow, or a bump)."""
    r = Rollout([], [], None, [], [], False, False, 0.0)
    for cell, a in zip(cells, actions):
        x = encode_observation(maze.set_state(maze.cell_state(*cell)), 'maze_codes')
        nx = encode_observation(maze.step(a).observation, 'maze_codes')
        r.inputs.append(torch.from_numpy(x).unsqueeze(0))
        r.next_inputs.append(torch.from_numpy(nx).unsqueeze(0))
        r.actions.append(int(a))
        r.task_rewards.append(0.0)
    return r


def _free(maze):
    return [(r, c) for r in range(maze.n) for c in range(maze.n) if maze.grid[r, c] == 0 and (r, c) != maze.exit]


def test_the_encoder_brings_each_input_down_to_4_x_4_or_less():
    assert ICM((5, 9, 9), 4).feature_size == 32 * 3 * 3      # the maze view: 2 layers
    assert ICM((1, 42, 42), 5).feature_size == 32 * 3 * 3    # ICM's own input: its 4 layers, 288 features
    assert ICM((1, 13, 16), 5).feature_size == 32 * 4 * 4    # Mario's tile view
    assert ICM((1, 64, 64), 6).feature_size == 32 * 4 * 4


def test_the_intrinsic_reward_falls_on_learned_transitions_and_stays_on_new_ones():
    torch.manual_seed(0)
    maze = Maze(11, layout_seed=1)
    free = _free(maze)
    rng = np.random.default_rng(0)
    seen = [free[i] for i in rng.permutation(len(free))[:12]]
    unseen = [c for c in free if c not in seen][:12]
    learned = _rollout(maze, seen, rng.integers(4, size=len(seen)))
    new = _rollout(maze, unseen, rng.integers(4, size=len(unseen)))
    icm = ICM((5, 9, 9), 4)
    optimizer = torch.optim.Adam(icm.parameters(), lr=1e-3)
    before_seen, before_new = (float(intrinsic_rewards(icm, [r], C)[0].mean()) for r in (learned, new))
    for _ in range(300):
        optimizer.zero_grad()
        icm_loss(icm, [learned], C).backward()
        optimizer.step()
    after_seen, after_new = (float(intrinsic_rewards(icm, [r], C)[0].mean()) for r in (learned, new))
    assert after_seen < 0.1 * before_seen
    assert after_new > 5 * after_seen  # what it has not seen still surprises it


def test_intrinsic_rewards_are_eta_halves_of_the_forward_error_per_rollout():
    torch.manual_seed(1)
    maze = Maze(7, layout_seed=7)
    icm = ICM((5, 9, 9), 4)
    a, b = _rollout(maze, _free(maze)[:3], [0, 1, 2]), _rollout(maze, _free(maze)[3:8], [3, 0, 1, 2, 3])
    got = intrinsic_rewards(icm, [a, b], CuriosityConstants(eta=0.5))
    assert [len(g) for g in got] == [3, 5]
    with torch.no_grad():
        x, nx = torch.cat(b.inputs), torch.cat(b.next_inputs)
        _, predicted, next_phi = icm(x, nx, torch.tensor(b.actions))
    np.testing.assert_allclose(got[1], 0.5 * 0.5 * ((predicted - next_phi) ** 2).sum(1).numpy(), rtol=1e-5)
    terms = {}
    loss = icm_loss(icm, [a, b], C, terms)
    expected = C.loss_scale * ((1 - C.beta) * 8 * terms['icm_inverse_loss'] + C.beta * 8 * terms['icm_forward_loss'])
    assert float(loss) == pytest.approx(expected, rel=1e-5)


def test_a_curious_worker_adds_the_intrinsic_reward_and_trains_icm_with_the_policy():
    """The network carries ICM (so pulls, the shared Adam and checkpoints do); the worker's rewards are r_f +
    r_i, its update moves ICM's weights and the policy's, and evaluating does not need ICM."""
    torch.manual_seed(2)
    maze = Maze(7, max_steps=50, layout_seed=7)
    config = A3CConfig(workers=1, curiosity=True, t_max=10, learning_rate=1e-3)
    a3c = A3C(config, (5, 9, 9), 4)
    assert a3c.model.icm is not None and build_network('maze', (5, 9, 9), 4).icm is None
    assert any(name.startswith('icm.') for name in a3c.model.state_dict())
    worker = Worker(0, config, a3c.model, a3c.optimizer, maze)
    pull(worker.local, worker.shared)
    r = worker.rollout()
    rewards = worker.rewards(r)
    np.testing.assert_allclose(rewards, np.array(r.task_rewards) + intrinsic_rewards(worker.local.icm, [r], C)[0])
    assert (rewards > 0).all()
    icm_before = [p.detach().clone() for p in a3c.model.icm.parameters()]
    actor_before = a3c.model.actor.weight.detach().clone()
    worker.apply(worker.loss(r, rewards))
    assert all(not torch.equal(p, q) for p, q in zip(icm_before, a3c.model.icm.parameters()))
    assert not torch.equal(actor_before, a3c.model.actor.weight)
    assert a3c.evaluate(maze, 1)['episodes'] == 1


@pytest.mark.parametrize('field,value', [('icm_eta', -1.0), ('icm_beta', 1.5), ('icm_loss_scale', -0.1)])
def test_bad_curiosity_constants_are_refused(field, value):
    with pytest.raises(ValueError, match=f'A3CConfig.{field}'):
        A3CConfig(**{field: value}).validate()


def test_a_checkpoint_says_whether_it_carries_icm(tmp_path):
    from trl_learning.checkpoint import load_checkpoint, save_checkpoint
    curious = A3C(A3CConfig(workers=1, curiosity=True), (5, 9, 9), 4)
    save_checkpoint(tmp_path / 'policy.pt', curious)
    load_checkpoint(tmp_path / 'policy.pt', A3C(A3CConfig(workers=1, curiosity=True), (5, 9, 9), 4))
    with pytest.raises(ValueError, match=r'checkpoint of network maze with ICM \(a3c.curiosity\) .* this learner is '
                                         r'maze without ICM'):
        load_checkpoint(tmp_path / 'policy.pt', A3C(A3CConfig(workers=1), (5, 9, 9), 4))


def test_a_batched_worker_shapes_and_trains_each_lane_with_pbrs_and_icm():
    """E = 2 lanes of one worker, each with its own PBRS shaper and episode, sharing ICM: updates run, each
    lane's reward is r_f + F + r_i of its own rollout, and ICM's weights move."""
    from trl_learning.a3c import BatchedWorker
    from trl_learning.demonstrations import PotentialShaperFactory
    from trl_sim.maze import demonstration
    torch.manual_seed(3)
    mazes = [Maze(7, max_steps=30, layout_seed=7) for _ in range(2)]
    views = [encode_observation(mazes[0].set_state(s), 'maze_codes') for _, s in demonstration(mazes[0])]
    factory = PotentialShaperFactory([views], 0.99, 'maze_codes')
    config = A3CConfig(workers=1, envs_per_worker=2, curiosity=True, t_max=8, learning_rate=1e-3)
    a3c = A3C(config, (5, 9, 9), 4)
    lanes = [Worker(k, config, a3c.model, a3c.optimizer, mazes[k], factory()) for k in range(2)]
    worker = BatchedWorker(lanes)
    before = [p.detach().clone() for p in a3c.model.icm.parameters()]
    for _ in range(6):  # past the 30-step episodes' ends: the shapers start new episodes
        worker.run_update()
    assert all(not torch.equal(p, q) for p, q in zip(before, a3c.model.icm.parameters()))
    pull(worker.local, worker.shared)
    rs = worker.rollouts()
    for lane, r in zip(lanes, rs):
        phi_before = lane.shaper.last_phi
        got = lane.rewards(r)
        frames = torch.cat(r.next_inputs).numpy()
        phi = factory.potential(frames)
        if r.terminated:
            phi[-1] = 0.0
        f = 0.99 * phi - np.concatenate([[phi_before], phi[:-1]])
        r_i = intrinsic_rewards(worker.local.icm, [r], C)[0]
        np.testing.assert_allclose(got, np.array(r.task_rewards) + f + r_i, atol=1e-9)


def test_a_curious_workers_episode_reports_the_icm_losses_and_a_plain_one_none():
    """EpisodeOutcome.icm_inverse_loss / icm_forward_loss: the means over the episode's updates of the per-step
    terms icm_loss gives (TensorBoard's loss/icm_*); None for a learner without ICM."""
    for curious in (True, False):
        torch.manual_seed(4)
        maze = Maze(7, max_steps=20, layout_seed=7)
        config = A3CConfig(workers=1, curiosity=curious, t_max=10, learning_rate=1e-3)
        a3c = A3C(config, (5, 9, 9), 4)
        worker = Worker(0, config, a3c.model, a3c.optimizer, maze)
        seen, outcome = [], None
        while outcome is None:  # 20 steps: two updates of 10
            pull(worker.local, worker.shared)
            r = worker.rollout()
            terms = {}
            if curious:
                icm_loss(worker.local.icm, [r], C, terms)
                seen.append(terms)
            rewards = worker.rewards(r)
            worker.apply(worker.loss(r, rewards))
            outcome = worker.finish_rollout(r, rewards)
        if curious:
            assert len(seen) == 2
            for name in ('icm_inverse_loss', 'icm_forward_loss'):
                assert getattr(outcome, name) == pytest.approx(sum(t[name] for t in seen) / 2, rel=1e-5)
        else:
            assert outcome.icm_inverse_loss is None and outcome.icm_forward_loss is None
