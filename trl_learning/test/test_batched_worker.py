"""A worker acting for E environments (a3c.BatchedWorker): one batched forward pass gives every lane exactly what
its own batch-1 pass would (LSTM states never mix), a lane whose episode ends resets only its own state, the
update is the gradient of the sum of the lanes' A3C losses, and A3C.train runs with envs_per_worker > 1."""
import copy
import dataclasses

import numpy as np
import pytest
import torch

from trl_learning.a3c import A3C, A3CConfig, BatchedWorker, SharedAdam, Worker
from trl_learning.a3c_loss import lanes_loss
from trl_learning.networks import build_network
from trl_learning.start_tickets import StartTicket
from trl_sim.maze import Maze, MazeFactory

SHAPE = (5, 9, 9)


def _lanes(n, max_steps=(50, 50, 50), config=None):
    config = config or A3CConfig(workers=1, t_max=5, seed=0)
    torch.manual_seed(0)
    shared = build_network(config.network, SHAPE, 4)
    optimizer = SharedAdam(shared.parameters(), lr=config.learning_rate)
    return [Worker(k, config, shared, optimizer, Maze(7, max_steps=max_steps[k], layout_seed=3)) for k in range(n)]


def test_the_batched_pass_gives_each_lane_its_own_batch_1_result():
    worker = BatchedWorker(_lanes(3))
    for lane in worker.lanes:  # three different LSTM states and observations
        lane.begin_episode()
    for k, lane in enumerate(worker.lanes):
        for _ in range(k + 1):
            lane.obs = lane.env.step(k % 4).observation
        lane.lstm_state = tuple(torch.randn_like(s) for s in lane.lstm_state)
    x = torch.cat([lane.encode(lane.obs) for lane in worker.lanes])
    h = torch.cat([lane.lstm_state[0] for lane in worker.lanes])
    c = torch.cat([lane.lstm_state[1] for lane in worker.lanes])
    with torch.no_grad():
        logits, values, (h2, c2) = worker.local(x, (h, c))
        for k, lane in enumerate(worker.lanes):
            l1, v1, (h1, c1) = worker.local(lane.encode(lane.obs), lane.lstm_state)
            assert torch.allclose(logits[k], l1[0], atol=1e-6) and torch.allclose(values[k], v1[0], atol=1e-6)
            assert torch.allclose(h2[k], h1[0], atol=1e-6) and torch.allclose(c2[k], c1[0], atol=1e-6)


def test_a_lane_whose_episode_ends_resets_only_its_own_state():
    worker = BatchedWorker(_lanes(2, max_steps=(3, 50)))  # lane 0 is truncated after 3 steps, lane 1 goes on
    first = worker.rollouts()
    assert len(first[0].actions) == 3 and first[0].truncated and len(first[1].actions) == 5
    for lane, r in zip(worker.lanes, first):
        lane.finish_rollout(r, np.array(r.task_rewards))
    carried = worker.lanes[1].lstm_state
    assert worker.lanes[0].obs is None and carried[0].abs().sum() > 0  # lane 1 kept its LSTM state
    second = worker.rollouts()
    assert torch.equal(second[1].initial_state[0], carried[0])            # ... and starts from it
    assert not second[0].initial_state[0].any()                           # lane 0 began afresh (zeros)
    assert worker.lanes[0].episode_steps == len(second[0].actions)


class OwnLimits:
    """Task starts whose start_id says the step limit: lane k's episodes get k * 4 steps (0: the task's)."""

    def __init__(self, k):
        self.k = k

    def sample(self, rng):
        return StartTicket(self.k + 1, None, max_steps=self.k * 4)


def test_each_lane_keeps_the_step_limit_of_its_own_start():
    lanes = _lanes(3, max_steps=(50, 50, 50), config=A3CConfig(workers=1, t_max=20, seed=0))
    for k, lane in enumerate(lanes):
        lane.start_source = OwnLimits(k)
    worker = BatchedWorker(lanes)
    out = worker.rollouts()
    lengths = [len(r.actions) for r in out]
    if any(r.terminated for r in out):
        pytest.skip('a lane found the exit by chance')
    assert lengths == [20, 4, 8] and [r.truncated for r in out] == [False, True, True]
    outcomes = [lane.finish_rollout(r, np.array(r.task_rewards)) for lane, r in zip(worker.lanes, out)]
    assert outcomes[0] is None and [(o.steps, o.success) for o in outcomes[1:]] == [(4, False), (8, False)]
    assert [r.bootstrap != 0.0 for r in out[1:]] == [True, True]  # a time limit: V(s_T) bootstraps


class RecordingOptimizer:
    """Stands in for the shared Adam: records the gradient the worker hands to the shared model."""

    def __init__(self, shared):
        self.shared, self.grads = shared, None

    def step(self):
        self.grads = [p.grad.clone() for p in self.shared.parameters()]


def test_the_update_is_the_clipped_gradient_of_the_sum_of_the_lanes_own_losses():
    """run_update replays all lanes in one padded batch (a3c_loss.lanes_loss); the gradient it hands to the
    shared model must be that of the sum of each lane's own loss, replayed alone (lane 0 ends after 3 of 5 steps,
    so padding and the mask matter)."""
    lanes = _lanes(2, max_steps=(3, 50), config=A3CConfig(workers=1, t_max=5, seed=0, max_grad_norm=0.5))
    worker = BatchedWorker(lanes)
    recorder = RecordingOptimizer(worker.shared)
    for lane in lanes:
        lane.optimizer = recorder
    taken = []
    rollouts = worker.rollouts
    worker.rollouts = lambda: taken.append(rollouts()) or taken[-1]
    reference = copy.deepcopy(worker.shared)
    worker.run_update()
    rs = taken[0]
    assert [len(r.actions) for r in rs] == [3, 5] and rs[0].truncated
    total = sum(lanes_loss(reference, [r], [np.array(r.task_rewards)], lanes[0].config) for r in rs)
    total.backward()
    torch.nn.utils.clip_grad_norm_(reference.parameters(), 0.5)
    for got, p in zip(recorder.grads, reference.parameters()):
        assert torch.allclose(got, p.grad, atol=1e-6)
    alone = lanes_loss(reference, rs[1:], [np.array(rs[1].task_rewards)], lanes[0].config)
    assert not torch.isclose(alone, total)  # the first lane's loss is in the sum


def test_a3c_trains_with_several_environments_per_worker():
    a3c = A3C(A3CConfig(workers=2, envs_per_worker=3, t_max=10, seed=0), SHAPE, 4)
    outcomes = a3c.train(MazeFactory(7, 30, layout_seed=3), 600, timeout_s=300)
    assert a3c.global_steps >= 600 and outcomes
    lanes = {o.worker for o in outcomes}
    # Outcomes are labelled by lane (worker * E + k), not by worker. Which worker gets the steps is up to the
    # scheduler (under load one may start late and take none), but >= 600 steps means one worker took >= 300, so
    # each of its 3 lanes (episodes <= 30 steps) finished an episode.
    assert lanes <= set(range(6)) and len(lanes) >= 3 and (lanes >= {0, 1, 2} or lanes >= {3, 4, 5})
    with pytest.raises(ValueError, match='envs_per_worker = 0'):
        A3CConfig(envs_per_worker=0).validate()


def test_each_lanes_state_after_a_rollout_is_its_own_inputs_replayed():
    """Replaying a lane's inputs from its initial state through the network gives the LSTM state the batched
    rollout left it with: no lane's state was computed from another's inputs or state."""
    worker = BatchedWorker(_lanes(3, max_steps=(4, 50, 50)))
    for _ in range(2):
        rs = worker.rollouts()
        for lane, r in zip(worker.lanes, rs):
            if not (r.terminated or r.truncated):
                with torch.no_grad():
                    _, _, state = worker.local.forward_sequence(torch.cat(r.inputs), r.initial_state)
                assert torch.allclose(state[0], lane.lstm_state[0], atol=1e-5)
                assert torch.allclose(state[1], lane.lstm_state[1], atol=1e-5)
                with torch.no_grad():  # the bootstrap is V(s_T) from this lane's own state
                    _, v, _ = worker.local(lane.encode(lane.obs), lane.lstm_state)
                assert r.bootstrap == pytest.approx(float(v[0]), abs=1e-5)
            lane.finish_rollout(r, np.array(r.task_rewards))


@pytest.mark.parametrize('lanes', [1, 3])
def test_each_frame_is_encoded_once_for_the_network_and_the_revisit_kernel(monkeypatch, lanes):
    """The worker hands its encoded frames to the hybrid reward's kernel, which would otherwise encode each
    frame again; and the kernel judges revisits as it does from raw frames."""
    from trl_learning import a3c, networks
    from trl_learning.hybrid_reward import HybridReward
    from trl_learning.trl_config import TRLConfig
    encoded, starts = [], []
    one, many, begin = networks.encode_observation, networks.encode_observations, Worker.begin_episode

    def count_one(obs, encoding):
        encoded.append(1)
        return one(obs, encoding)

    def count_many(obs, encoding):
        encoded.append(len(obs))
        return many(obs, encoding)

    def count_begin(worker):
        starts.append(1)
        begin(worker)
    monkeypatch.setattr(networks, 'encode_observation', count_one)  # the kernel's import
    monkeypatch.setattr(a3c, 'encode_observation', count_one)
    monkeypatch.setattr(a3c, 'encode_observations', count_many)
    monkeypatch.setattr(Worker, 'begin_episode', count_begin)

    def shaper():
        return HybridReward(TRLConfig(variant='rcg'), 50, observation_encoding='maze_codes')
    ws = _lanes(lanes, max_steps=(8, 50, 50))  # lane 0 is truncated after 8 steps: a new episode, a new frame
    for w in ws:
        w.shaper = shaper()
    worker = ws[0] if lanes == 1 else BatchedWorker(ws)
    for _ in range(3):
        worker.run_update()
    assert len(starts) > len(ws)
    assert sum(encoded) == sum(w.total_steps for w in ws) + len(starts)  # every frame once, reset frames too
    r = ws[-1].rollout() if lanes == 1 else worker.rollouts()[-1]
    obs = np.stack(r.next_observations)
    assert np.array_equal(shaper().shape(obs, np.zeros(len(obs)), torch.cat(r.next_inputs).numpy()).revisited,
                          shaper().shape(obs, np.zeros(len(obs))).revisited)


def test_one_hint_call_serves_every_lane_and_each_lane_gets_its_own_hints():
    """The batched worker asks hint_fn once per update for all lanes' steps (one EvaluateTendency request in
    the node suite, not E) and hands each lane the hints of its own observations."""
    from trl_learning.hybrid_reward import HybridReward
    from trl_learning.trl_config import TRLConfig
    calls = []

    def hint(o):  # a fingerprint of the (egocentric) view, never 0
        return 1.0 + float((o.ravel().astype(np.int64) * np.arange(o.size)).sum() % 997)

    def hint_fn(batch):
        calls.append(len(batch))
        return np.array([hint(o) for o in batch])
    ws = _lanes(3, max_steps=(3, 50, 50))
    for w in ws:
        w.shaper = HybridReward(TRLConfig(variant='trl', tendency_scale=0.5), 50, hint_fn=hint_fn,
                                observation_encoding='maze_codes')
    worker = BatchedWorker(ws)
    shaped = []
    rewards = Worker.rewards

    def spy(lane, r, hints=None):
        out = rewards(lane, r, hints)
        shaped.append((r, out))
        return out
    Worker.rewards = spy
    try:
        worker.run_update()
    finally:
        Worker.rewards = rewards
    assert calls == [3 + 5 + 5]  # one call: lane 0 was truncated after 3 steps, the others did t_max = 5
    for r, out in shaped:  # a tendency term is 0 (a revisit) or this lane's own hint
        tendency = out - np.array(r.task_rewards)
        expected = 0.5 * np.array([hint(o) for o in r.next_observations])
        assert np.all((tendency == 0) | np.isclose(tendency, expected)) and np.any(tendency != 0)


@pytest.mark.parametrize('encoding, shared', [('maze_codes', True), (None, False)])
def test_the_kernel_gets_the_networks_frames_only_when_it_takes_the_same_encoding(monkeypatch, encoding, shared):
    """A shaper with another encoding (None: kernel.normalise of the raw frames) must get the raw frames, not the
    network's one-hot ones."""
    from trl_learning.hybrid_reward import HybridReward
    from trl_learning.trl_config import TRLConfig
    given = []
    shape = HybridReward.shape

    def spy(self, obs, task, kernel_inputs=None, hints=None, terminated=False):
        given.append(kernel_inputs)
        return shape(self, obs, task, kernel_inputs, hints, terminated)
    monkeypatch.setattr(HybridReward, 'shape', spy)
    [w] = _lanes(1)
    w.shaper = HybridReward(TRLConfig(variant='rcg'), 50, observation_encoding=encoding)
    w.run_update()
    assert len(given) == 1 and (given[0] is not None) == shared
    if shared:
        assert given[0].shape == (5, 5, 9, 9)  # t_max frames, one-hot


class Learning:
    """Task starts whose tickets say `learning` for the lanes in `measured` (a candidate's SuccessRate rollouts
    under curriculum_node's candidate_learning), 'all' for the rest."""

    def __init__(self, k, measured, learning='none'):
        self.k, self.measured, self.learning = k, measured, learning

    def sample(self, rng):
        return StartTicket(self.k + 1, None, learning=self.learning if self.k in self.measured else 'all')


def _params(model):
    return [p.detach().clone() for p in model.parameters()]


@pytest.mark.parametrize('measured,changes', [((0, 1), False), ((0,), True), ((), True)])
def test_lanes_measuring_a_candidate_act_and_report_but_no_update_learns_from_them(measured, changes):
    """Lanes whose tickets say learning none leave the shared model as it was; a learning lane beside them still
    updates it."""
    lanes = _lanes(2, config=A3CConfig(workers=1, t_max=5, seed=0))
    for k, lane in enumerate(lanes):
        lane.start_source = Learning(k, measured)
    worker = BatchedWorker(lanes)
    before = _params(worker.shared)
    outcomes = worker.run_update()
    moved = any(not torch.equal(a, b) for a, b in zip(before, worker.shared.parameters()))
    assert moved == changes and outcomes == [] and [lane.episode_steps for lane in lanes] == [5, 5]
    expected = ['none' if k in measured else 'all' for k in range(2)]
    assert [lane.learning for lane in lanes] == expected


def test_a_plain_worker_makes_no_update_from_an_episode_it_learns_nothing_from():
    lanes = _lanes(1)
    lane = lanes[0]
    lane.start_source = Learning(0, (0,))
    before = _params(lane.shared)
    lane.run_update()
    assert all(torch.equal(a, b) for a, b in zip(before, lane.shared.parameters()))


def test_a_gains_rollout_trains_the_policy_on_its_positive_advantages_only_and_gets_no_entropy_bonus():
    """learning 'gains' (a candidate's SuccessRate episode under candidate_learning gains): the loss is
    -sum over steps of log pi(a|s) * max(A, 0) plus the critic's term ('actor_gains': without it), against the
    definition computed here."""
    lanes = _lanes(1, config=A3CConfig(workers=1, t_max=8, seed=0, entropy_coef=0.5))
    r = BatchedWorker(lanes).rollouts()[0]
    rewards = np.array([0.0, 1.0, -1.0, 0.0, 0.5, 0.0, -0.5, 0.0])[:len(r.actions)]
    config, model = lanes[0].config, lanes[0].local
    r.learning = 'gains'
    got = lanes_loss(model, [r], [rewards], config)
    logits, values, _ = model.forward_lanes(torch.cat(r.inputs).unsqueeze(1), r.initial_state)
    log_p = torch.log_softmax(logits[:, 0], -1).gather(-1, torch.as_tensor(r.actions).unsqueeze(-1)).squeeze(-1)
    v = values[:, 0]
    returns, running = np.zeros(len(rewards)), r.bootstrap
    for t in reversed(range(len(rewards))):
        running = rewards[t] + config.gamma * running
        returns[t] = running
    advantages = returns - v.detach().numpy()
    assert (advantages > 0).any() and (advantages < 0).any()  # both kinds of step are in the test
    expected = (-(log_p * torch.as_tensor(np.maximum(advantages, 0), dtype=torch.float32)).sum()
                + config.value_loss_coef * 0.5 * ((torch.as_tensor(returns, dtype=torch.float32) - v) ** 2).sum())
    assert torch.isclose(got, expected, atol=1e-5)
    r.learning = 'actor_gains'  # the same without the critic's term
    policy_only = -(log_p * torch.as_tensor(np.maximum(advantages, 0), dtype=torch.float32)).sum()
    assert torch.isclose(lanes_loss(model, [r], [rewards], config), policy_only, atol=1e-5)
    r.learning = 'all'
    assert not torch.isclose(lanes_loss(model, [r], [rewards], config), got)


def test_the_logged_entropy_is_the_policys_whether_or_not_it_is_in_the_bonus():
    lanes = _lanes(1, config=A3CConfig(workers=1, t_max=6, seed=0))
    r = BatchedWorker(lanes).rollouts()[0]
    rewards = np.zeros(len(r.actions))
    logged = {}
    for learning in ('all', 'gains'):
        r.learning, terms = learning, {}
        lanes_loss(lanes[0].local, [r], [rewards], lanes[0].config, terms)
        logged[learning] = terms['entropy']
    assert logged['gains'] == pytest.approx(logged['all']) and logged['all'] > 1.0  # near ln 4 at the start


def test_normalised_advantages_are_the_updates_own_z_scores_in_the_policy_term_only():
    """A3CConfig.normalize_advantage: the loss of two lanes' rollouts against its definition computed here: the
    policy term with (A - mean) / (std + 1e-8) over both lanes' steps, the critic's and the entropy's as plain
    A3C's; an update whose advantages are all negative then pushes down as many actions as it pushes up."""
    config = A3CConfig(workers=1, t_max=6, seed=0, normalize_advantage=True)
    lanes = _lanes(2, config=config)
    rs = BatchedWorker(lanes).rollouts()
    rewards = [np.full(len(r.actions), -0.5) for r in rs]  # a failing stretch: every advantage below 0
    model = lanes[0].local
    got = lanes_loss(model, rs, rewards, config)
    log_ps, values, entropies, advantages, returns = [], [], [], [], []
    for r, rw in zip(rs, rewards):
        logits, v, _ = model.forward_lanes(torch.cat(r.inputs).unsqueeze(1), r.initial_state)
        log_all = torch.log_softmax(logits[:, 0], -1)
        log_ps.append(log_all.gather(-1, torch.as_tensor(r.actions).unsqueeze(-1)).squeeze(-1))
        entropies.append(-(log_all.exp() * log_all).sum(-1))
        values.append(v[:, 0])
        ret, running = np.zeros(len(rw)), r.bootstrap
        for t in reversed(range(len(rw))):
            running = rw[t] + config.gamma * running
            ret[t] = running
        returns.append(ret)
        advantages.append(ret - v[:, 0].detach().numpy())
    plain = np.concatenate(advantages)
    assert (plain < 0).all()
    z = (plain - plain.mean()) / (plain.std() + 1e-8)
    log_p, v, entropy = torch.cat(log_ps), torch.cat(values), torch.cat(entropies)
    ret = torch.as_tensor(np.concatenate(returns), dtype=torch.float32)
    expected = (-(log_p * torch.as_tensor(z, dtype=torch.float32)).sum()
                + config.value_loss_coef * 0.5 * ((ret - v) ** 2).sum() - config.entropy_coef * entropy.sum())
    assert torch.isclose(got, expected, atol=1e-4)
    assert (z > 0).any() and (z < 0).any() and abs(z.mean()) < 1e-6
    plain_config = A3CConfig(workers=1, t_max=6, seed=0)
    assert not torch.isclose(lanes_loss(model, rs, rewards, plain_config), got)


def test_with_an_entropy_target_the_coefficient_follows_sacs_rule_and_the_loss_uses_it():
    """A3CConfig.entropy_target: after an update of mean entropy H, beta <- beta * exp(rate * (target - H)) in
    [1e-6, 1]; the next update's loss takes the new beta; without a target beta stays entropy_coef."""
    import math
    from trl_learning.a3c_loss import EntropyCoefficient
    config = A3CConfig(workers=1, t_max=6, seed=0, entropy_target=1.0, entropy_adapt_rate=0.5)
    coef = EntropyCoefficient(config)
    coef.after_update({'entropy': 1.386})  # flatter than the target: beta falls
    assert coef.value == pytest.approx(0.01 * math.exp(0.5 * (1.0 - 1.386)))
    coef.after_update({'entropy': 0.2})  # sharper: it rises
    assert coef.value == pytest.approx(0.01 * math.exp(0.5 * (1.0 - 1.386)) * math.exp(0.5 * 0.8))
    for _ in range(200):
        coef.after_update({'entropy': 0.0})
    assert coef.value == 1.0  # the bound
    fixed = EntropyCoefficient(A3CConfig(workers=1))
    fixed.after_update({'entropy': 0.0})
    assert fixed.value == 0.01
    # the worker's loss uses the coefficient it holds, and logs it
    lanes = _lanes(1, config=config)
    r = BatchedWorker(lanes).rollouts()[0]
    rewards = np.zeros(len(r.actions))
    model, lane = lanes[0].local, lanes[0]
    lane.entropy_coef.value = 0.25
    terms = {}
    got = lanes_loss(model, [r], [rewards], config, terms, lane.entropy_coef.value)
    plain = lanes_loss(model, [r], [rewards], dataclasses.replace(config, entropy_coef=0.25))
    assert torch.isclose(got, plain) and terms['entropy_coef'] == 0.25
    lane.loss(r, rewards)
    assert lane.entropy_coef.value == pytest.approx(0.25 * math.exp(0.5 * (1.0 - terms['entropy'])), rel=1e-6)
    with pytest.raises(ValueError, match='A3CConfig.entropy_target'):
        A3CConfig(entropy_target=-1.0).validate()
