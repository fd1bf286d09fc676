"""Oracle tests for the A3C glue (a3c.Worker: rollout -> rewards -> loss -> apply), against hand-computed values.

The environment is scripted (observation k after step t, a known task reward per step, terminated or truncated at
a chosen step) and so is the network: `TableNet` gives observation k the logits LOGITS[k] and the value VALUES[k]
(set by hand, both trainable), so every number the worker should produce can be written down in closed form:

- shaped reward of step t (Eq. 3): r_f(s_{t+1}) + lambda T(s_{t+1}), the tendency term 0 when s_{t+1} is a
  revisit (Eq. 1-2: same observation among the d most recent frames of the episode, the reset frame included);
- bootstrap B: 0 when the rollout ends terminated, V(s_T) when it is truncated or cut by t_max;
- R_t = sum_{k=t}^{T-1} gamma^(k-t) r_k + gamma^(T-t) B (closed form, not returns.py's recursion);
- loss = -sum_t log pi(a_t|s_t) A_t + value_loss_coef * 0.5 * sum_t (R_t - V_t)^2 - entropy_coef * sum_t H_t,
  as a3c.Worker.loss documents (ikostrikov/pytorch-a3c's form), A_t = R_t - V_t (or GAE for gae_lambda < 1).

Actions are sampled by the worker; the expectations use the actions it reports (and the env checks it got them).
"""
import copy

import numpy as np
import pytest
import torch
from torch import nn

from trl_learning import a3c
from trl_learning.a3c import A3CConfig, SharedAdam, Worker
from trl_learning.hybrid_reward import HybridReward
from trl_learning.trl_config import TRLConfig
from trl_common.task_types import Step

LOGITS = np.array([[0.5, -0.2, 0.1], [-0.3, 0.4, 0.0], [0.2, 0.2, -0.6], [1.0, -0.5, 0.3],
                   [-0.1, 0.6, -0.4], [0.0, -0.8, 0.7], [0.3, 0.1, -0.2], [-0.6, 0.2, 0.5]])
VALUES = np.array([0.3, -0.7, 1.1, 2.5, -1.9, 0.6, 1.7, -0.4])   # distinct: a wrong V(.) shows
HINTS = np.array([0.9, -0.4, 0.7, -0.8, 0.2, -0.6, 0.5, 1.0])    # T(s) of observation k, distinct too


def obs(k):
    """Observation k: a 1 x 1 depth image holding k (ids 1 apart: the revisit kernel gives exp(-1) < 0.9)."""
    return np.full((1, 1), float(k), dtype=np.float32)


def ids_of(batch):
    return [int(round(float(o))) for o in np.asarray(batch).reshape(len(batch), -1)[:, 0]]


class TableNet(nn.Module):
    """Observation k -> logits[k], values[k] + state_coef * (steps since the initial LSTM state). The 'LSTM state'
    is a step counter, so a replay from the wrong state gives other values when state_coef != 0."""

    def __init__(self, logits, values, state_coef=0.0):
        super().__init__()
        self.logits = nn.Parameter(torch.tensor(np.asarray(logits), dtype=torch.float32))
        self.values = nn.Parameter(torch.tensor(np.asarray(values), dtype=torch.float32))
        self.state_coef = state_coef
        self.input_shape, self.num_actions = (1, 1, 1), self.logits.shape[1]

    def initial_state(self, batch=1):
        return torch.zeros(batch, 1), torch.zeros(batch, 1)

    def forward(self, x, state=None):
        state = self.initial_state(x.shape[0]) if state is None else state
        k = x.reshape(-1).round().long()
        h = state[0] + 1
        return self.logits[k], self.values[k] + self.state_coef * h.reshape(-1), (h, state[1])

    def forward_lanes(self, x, state):  # (T, E, ...): step by step, as the worker acted
        logits, values = [], []
        for t in range(x.shape[0]):
            lg, v, state = self.forward(x[t], state)
            logits.append(lg)
            values.append(v)
        return torch.stack(logits), torch.stack(values), state


class ScriptedEnv:
    """reset -> obs(ids[0]); step t (1-based) -> obs(ids[t]), task reward task[t-1]; `end` = (kind, step)."""

    def __init__(self, ids, task, end=None):
        self.ids, self.task, self.end = ids, task, end
        self.actions, self.t = [], 0

    def reset_to(self, start):
        self.t = 0
        return obs(self.ids[0])

    def step(self, action):
        self.actions.append(int(action))
        self.t += 1
        kind, at = self.end or (None, None)
        return Step(obs(self.ids[self.t]), {'task': float(self.task[self.t - 1])},
                    terminated=kind == 'terminated' and self.t == at, truncated=kind == 'truncated' and self.t == at)


class BanditEnv:
    """One state (observation 0), two actions; every episode is one step: reward 1 for action 0, 0 for action 1."""

    def reset_to(self, start):
        return obs(0)

    def step(self, action):
        return Step(obs(0), {'task': 1.0 if action == 0 else 0.0}, terminated=True, truncated=False)


def make_worker(monkeypatch, env, cfg, net, shaper=None, optimizer=None):
    """A Worker whose shared and local networks are copies of `net` (SGD with lr 0 unless told otherwise)."""
    monkeypatch.setattr(a3c, 'build_network', lambda *args, **kwargs: copy.deepcopy(net))
    shared = copy.deepcopy(net)
    opt = optimizer(shared.parameters()) if optimizer else torch.optim.SGD(shared.parameters(), lr=0.0)
    return Worker(0, cfg, shared, opt, env, shaper=shaper)


def config(**kw):
    return A3CConfig(workers=1, observation_encoding='depth', **kw)


def log_softmax(z):
    z = np.asarray(z, dtype=np.float64)
    return z - np.log(np.exp(z - z.max()).sum()) - z.max()


def expected_returns(rewards, bootstrap, gamma):
    T = len(rewards)
    return np.array([sum(gamma ** (k - t) * rewards[k] for k in range(t, T)) + gamma ** (T - t) * bootstrap
                     for t in range(T)])


def expected_loss(state_ids, actions, rewards, values, bootstrap, cfg, advantages=None):
    """The documented A3C loss in closed form, and its gradient w.r.t. each observation's logits and value."""
    R = expected_returns(rewards, bootstrap, cfg.gamma)
    A = R - values if advantages is None else advantages
    loss = 0.0
    g_logits, g_values = np.zeros_like(LOGITS), np.zeros_like(VALUES)
    for t, (k, a) in enumerate(zip(state_ids, actions)):
        logp = log_softmax(LOGITS[k])
        p = np.exp(logp)
        H = -(p * logp).sum()
        loss += -logp[a] * A[t] + cfg.value_loss_coef * 0.5 * (R[t] - values[t]) ** 2 - cfg.entropy_coef * H
        # d(-logp[a] A)/dz = -A (e_a - p); dH/dz = -p (log p + H)
        g_logits[k] += -A[t] * (np.eye(len(p))[a] - p) + cfg.entropy_coef * p * (logp + H)
        g_values[k] += -cfg.value_loss_coef * (R[t] - values[t])
    return loss, g_logits, g_values, R


# --- shaped rewards: Eq. 3 judged on s_{t+1}, revisits zeroed, lambda scaling ---------------------------------

# reset 0, then steps 1..7 reach 1, 2, 1, 3, 0, 2, 4 (terminated at 7); t_max 4: two rollouts of 4 and 3 steps
SHAPE_IDS = [0, 1, 2, 1, 3, 0, 2, 4]
SHAPE_TASK = [0.0, 0.5, 0.3, -0.25, -0.1, 0.2, 1.0]   # revisits keep their task reward r_f
# s_{t+1}: 1 new, 2 new, 1 seen at step 1, 3 new, 0 is the reset frame, 2 seen at step 2 (previous rollout), 4 new
SHAPE_REVISITED = [False, False, True, False, True, True, False]


@pytest.mark.parametrize('scale', [1e-3, 0.5])  # the paper's lambda, and one large enough to dominate
def test_shaped_rewards_hint_the_state_each_step_arrives_at(monkeypatch, scale):
    calls = []

    def hint_fn(batch):
        calls.append(ids_of(batch))
        return HINTS[ids_of(batch)]
    shaper = HybridReward(TRLConfig(tendency_scale=scale), max_episode_steps=50, hint_fn=hint_fn)  # d = 10
    env = ScriptedEnv(SHAPE_IDS, SHAPE_TASK, end=('terminated', 7))
    w = make_worker(monkeypatch, env, config(t_max=4), TableNet(LOGITS, VALUES), shaper=shaper)
    got = []
    for _ in range(2):
        r = w.rollout()
        got += list(w.rewards(r))
    assert r.terminated and env.t == 7
    arrived = SHAPE_IDS[1:]                            # s_{t+1} of step t: never s_t
    assert calls == [arrived[:4], arrived[4:]]         # one hint batch per rollout, of the states arrived at
    expected = [task + (0.0 if rev else scale * HINTS[k])
                for task, k, rev in zip(SHAPE_TASK, arrived, SHAPE_REVISITED)]
    assert got == pytest.approx(expected, rel=1e-12, abs=1e-15)
    assert w.episode_hinted == SHAPE_REVISITED.count(False)


def test_episode_outcome_sums_the_shaped_and_the_task_rewards(monkeypatch):
    shaper = HybridReward(TRLConfig(tendency_scale=0.5), max_episode_steps=50, hint_fn=lambda b: HINTS[ids_of(b)])
    env = ScriptedEnv(SHAPE_IDS, SHAPE_TASK, end=('terminated', 7))
    w = make_worker(monkeypatch, env, config(t_max=4), TableNet(LOGITS, VALUES), shaper=shaper)
    assert w.run_update() is None
    outcome = w.run_update()
    tendency = sum(0.5 * HINTS[k] for k, rev in zip(SHAPE_IDS[1:], SHAPE_REVISITED) if not rev)
    assert outcome.steps == 7 and outcome.success
    assert outcome.task_return == pytest.approx(sum(SHAPE_TASK))
    assert outcome.total_return == pytest.approx(sum(SHAPE_TASK) + tendency)
    assert outcome.hinted_steps == 4


@pytest.mark.parametrize('variant', [None, 'plain', 'rcg'])
def test_without_the_tendency_term_the_reward_is_the_task_reward(monkeypatch, variant):
    def never(batch):
        raise AssertionError('hint_fn called without the tendency reward')
    shaper = None if variant is None else HybridReward(TRLConfig(variant=variant), 50, hint_fn=never)
    env = ScriptedEnv(SHAPE_IDS, SHAPE_TASK, end=('terminated', 7))
    w = make_worker(monkeypatch, env, config(t_max=7), TableNet(LOGITS, VALUES), shaper=shaper)
    r = w.rollout()
    assert list(w.rewards(r)) == SHAPE_TASK and w.episode_hinted == 0


# --- bootstraps and the loss --------------------------------------------------------------------------------

# reset 5, steps reach 1, 6, 3, 7, 2, ...: V(s_2) = 1.7 and V(s_3) = 2.5 differ, so a bootstrap from s_{T-1} shows
LOSS_IDS = [5, 1, 6, 3, 7, 2, 4, 0]
LOSS_TASK = [0.2, -0.5, 1.0, 0.4, -0.3, 0.6, 0.1]
T = 3
CASES = {  # name: (env end, t_max, bootstrap B)
    'terminated': (('terminated', T), 5, 0.0),                  # s_T terminal: worth 0
    'truncated': (('truncated', T), 5, VALUES[LOSS_IDS[T]]),    # the step limit: V(s_T) of the final observation
    'cut_by_t_max': (None, T, VALUES[LOSS_IDS[T]]),             # the episode goes on: V(s_T)
}
CONFIGS = {
    'defaults': {},                                             # gamma .99, value coef .5, entropy coef .01
    'custom': dict(gamma=0.9, value_loss_coef=0.3, entropy_coef=0.05),
}


def _one_rollout(monkeypatch, case, cfg_name, **cfg_kw):
    end, t_max, bootstrap = CASES[case]
    cfg = config(t_max=t_max, **CONFIGS[cfg_name], **cfg_kw)
    env = ScriptedEnv(LOSS_IDS, LOSS_TASK, end=end)
    w = make_worker(monkeypatch, env, cfg, TableNet(LOGITS, VALUES))
    torch.manual_seed(1)
    r = w.rollout()
    assert r.actions == env.actions and len(r.actions) == T
    return w, r, cfg, bootstrap


@pytest.mark.parametrize('case', sorted(CASES))
def test_rollout_ends_and_bootstraps(monkeypatch, case):
    w, r, _, bootstrap = _one_rollout(monkeypatch, case, 'defaults')
    assert (r.terminated, r.truncated) == (case == 'terminated', case == 'truncated')
    assert r.task_rewards == LOSS_TASK[:T]
    assert ids_of(r.next_observations) == LOSS_IDS[1:T + 1]
    assert ids_of([x.numpy() for x in r.inputs]) == LOSS_IDS[:T]     # actions were chosen from s_0 .. s_{T-1}
    assert r.bootstrap == pytest.approx(bootstrap, abs=1e-6)


@pytest.mark.parametrize('cfg_name', sorted(CONFIGS))
@pytest.mark.parametrize('case', sorted(CASES))
def test_loss_and_its_gradient_match_the_closed_form(monkeypatch, case, cfg_name):
    w, r, cfg, bootstrap = _one_rollout(monkeypatch, case, cfg_name)
    rewards = w.rewards(r)
    loss = w.loss(r, rewards)
    want, g_logits, g_values, R = expected_loss(LOSS_IDS[:T], r.actions, LOSS_TASK[:T], VALUES[LOSS_IDS[:T]],
                                                bootstrap, cfg)
    if case == 'terminated':
        assert R[-1] == pytest.approx(LOSS_TASK[T - 1])  # no bootstrap at all
    else:
        assert R[-1] == pytest.approx(LOSS_TASK[T - 1] + cfg.gamma * VALUES[LOSS_IDS[T]])
    assert float(loss.detach()) == pytest.approx(want, rel=1e-5, abs=1e-6)
    loss.backward()
    assert w.local.values.grad.numpy() == pytest.approx(g_values, rel=1e-4, abs=1e-6)
    assert w.local.logits.grad.numpy() == pytest.approx(g_logits, rel=1e-4, abs=1e-6)


def test_a_terminated_rollout_never_bootstraps(monkeypatch):
    """s_T terminal is worth 0 whatever value the rollout carries: the loss does not read r.bootstrap then."""
    w, r, cfg, _ = _one_rollout(monkeypatch, 'terminated', 'custom')
    r.bootstrap = 123.0
    want, _, _, _ = expected_loss(LOSS_IDS[:T], r.actions, LOSS_TASK[:T], VALUES[LOSS_IDS[:T]], 0.0, cfg)
    assert float(w.loss(r, w.rewards(r)).detach()) == pytest.approx(want, rel=1e-5, abs=1e-6)


@pytest.mark.parametrize('case', sorted(CASES))
def test_gae_advantage_with_lambda_below_one(monkeypatch, case):
    w, r, cfg, bootstrap = _one_rollout(monkeypatch, case, 'custom', gae_lambda=0.5)
    v_next = np.append(VALUES[LOSS_IDS[1:T]], bootstrap)
    v = VALUES[LOSS_IDS[:T]]
    delta = np.array(LOSS_TASK[:T]) + cfg.gamma * v_next - v
    adv = np.array([sum((cfg.gamma * 0.5) ** (k - t) * delta[k] for k in range(t, T)) for t in range(T)])
    want, g_logits, _, _ = expected_loss(LOSS_IDS[:T], r.actions, LOSS_TASK[:T], v, bootstrap, cfg, advantages=adv)
    loss = w.loss(r, w.rewards(r))
    assert float(loss.detach()) == pytest.approx(want, rel=1e-5, abs=1e-6)
    loss.backward()
    assert w.local.logits.grad.numpy() == pytest.approx(g_logits, rel=1e-4, abs=1e-6)


def test_a_later_rollout_replays_and_bootstraps_from_the_carried_lstm_state(monkeypatch):
    """Values depend on the LSTM state (steps since the episode began): the second rollout of an episode must be
    replayed from the state it started in, and bootstrap with the state after its last step."""
    beta = 0.25
    cfg = config(t_max=2, **CONFIGS['custom'])
    env = ScriptedEnv(LOSS_IDS, LOSS_TASK)
    w = make_worker(monkeypatch, env, cfg, TableNet(LOGITS, VALUES, state_coef=beta))
    torch.manual_seed(2)
    first = w.rollout()
    assert first.bootstrap == pytest.approx(VALUES[LOSS_IDS[2]] + beta * 3, abs=1e-6)
    r = w.rollout()                                   # steps 3 and 4 (t = 2, 3), from the state after 2 steps
    v = np.array([VALUES[LOSS_IDS[t]] + beta * (t + 1) for t in (2, 3)])
    bootstrap = VALUES[LOSS_IDS[4]] + beta * 5
    assert r.bootstrap == pytest.approx(bootstrap, abs=1e-6)
    want, _, g_values, _ = expected_loss(LOSS_IDS[2:4], r.actions, LOSS_TASK[2:4], v, bootstrap, cfg)
    loss = w.loss(r, w.rewards(r))
    assert float(loss.detach()) == pytest.approx(want, rel=1e-5, abs=1e-6)
    loss.backward()
    assert w.local.values.grad.numpy() == pytest.approx(g_values, rel=1e-4, abs=1e-6)


def test_bootstrap_of_the_real_network_continues_the_replayed_lstm(monkeypatch):
    """With the real ActorCritic (LSTM): r.bootstrap is V(s_T) from the state the replay reaches after s_{T-1}."""
    from trl_sim.maze import Maze
    cfg = A3CConfig(workers=1, t_max=4)
    a = a3c.A3C(cfg, (5, 9, 9), 4)
    maze = Maze(7, 100, layout_seed=3)
    w = Worker(0, cfg, a.model, a.optimizer, maze)
    torch.manual_seed(0)
    w.rollout()
    r = w.rollout()                                   # a mid-episode rollout, from a carried, non-zero state
    assert not (r.terminated or r.truncated) and any(s.abs().sum() > 0 for s in r.initial_state)
    with torch.no_grad():
        _, values, _ = w.local.forward_sequence(torch.cat(r.inputs + [w.encode(w.obs)]), r.initial_state)
    assert r.bootstrap == pytest.approx(float(values[-1]), abs=1e-5)
    assert r.bootstrap != pytest.approx(float(values[-2]), abs=1e-5)


# --- the policy gradient on a 2-action bandit ---------------------------------------------------------------

BANDIT_LOGITS = [[0.2, -0.1]]
BANDIT_SEED = 1  # with it, the first sampled action is 0 (asserted)


def _bandit(monkeypatch, optimizer, **cfg_kw):
    cfg = config(t_max=1, **{'entropy_coef': 0.0, **cfg_kw})
    w = make_worker(monkeypatch, BanditEnv(), cfg, TableNet(BANDIT_LOGITS, [0.0]), optimizer=optimizer)
    return w, cfg


def _pi0(model):
    return float(torch.softmax(model.logits.detach()[0], 0)[0])


def test_bandit_policy_gradient_is_the_hand_computed_one(monkeypatch):
    """Action 0 taken, reward 1, V = 0: advantage +1, and d(-log pi(0) A)/dz = -A (e_0 - pi) = (pi_0 - 1, pi_1)."""
    w, _ = _bandit(monkeypatch, None)
    torch.manual_seed(BANDIT_SEED)
    r = w.rollout()
    assert r.actions == [0] and r.terminated and r.bootstrap == 0.0
    loss = w.loss(r, w.rewards(r))
    loss.backward()
    pi = np.exp(log_softmax(BANDIT_LOGITS[0]))
    assert w.local.logits.grad.numpy()[0] == pytest.approx([pi[0] - 1.0, pi[1]], rel=1e-5)
    assert w.local.values.grad.numpy() == pytest.approx([-0.5 * (1.0 - 0.0)], rel=1e-5)  # value coef 0.5


def test_one_update_with_a_positive_advantage_raises_the_probability_of_the_action(monkeypatch):
    lr = 0.5
    w, _ = _bandit(monkeypatch, lambda params: torch.optim.SGD(params, lr=lr))
    before = _pi0(w.shared)
    torch.manual_seed(BANDIT_SEED)
    outcome = w.run_update()                          # sync, rollout, rewards, loss, apply to the shared model
    assert outcome.success and outcome.steps == 1
    pi = np.exp(log_softmax(BANDIT_LOGITS[0]))
    grad = np.array([pi[0] - 1.0, pi[1]])             # under max_grad_norm = 50: not clipped
    assert w.shared.logits.detach().numpy()[0] == pytest.approx(np.array(BANDIT_LOGITS[0]) - lr * grad, rel=1e-5)
    assert w.shared.values.detach().numpy() == pytest.approx([lr * 0.5], rel=1e-5)
    assert _pi0(w.shared) > before


def test_the_shared_adam_update_also_raises_it(monkeypatch):
    w, _ = _bandit(monkeypatch, lambda params: SharedAdam(params, lr=1e-2))
    before = _pi0(w.shared)
    torch.manual_seed(BANDIT_SEED)
    w.run_update()
    assert _pi0(w.shared) > before


def test_the_update_is_clipped_to_max_grad_norm(monkeypatch):
    lr, clip = 0.5, 0.1
    w, _ = _bandit(monkeypatch, lambda params: torch.optim.SGD(params, lr=lr), max_grad_norm=clip)
    torch.manual_seed(BANDIT_SEED)
    w.run_update()
    pi = np.exp(log_softmax(BANDIT_LOGITS[0]))
    grad_logits, grad_value = np.array([pi[0] - 1.0, pi[1]]), np.array([-0.5])
    scale = clip / np.sqrt((grad_logits ** 2).sum() + (grad_value ** 2).sum())
    assert scale < 1
    assert w.shared.logits.detach().numpy()[0] == pytest.approx(
        np.array(BANDIT_LOGITS[0]) - lr * scale * grad_logits, rel=1e-4)
    assert w.shared.values.detach().numpy() == pytest.approx(-lr * scale * grad_value, rel=1e-4)


@pytest.mark.parametrize('case', sorted(CASES))
def test_the_logged_loss_terms_are_the_closed_forms_parts_per_step(monkeypatch, case):
    """lanes_loss(..., terms): policy loss, value loss and entropy per step, each the closed form's part (for
    TensorBoard); the episode's outcome carries their mean over its updates."""
    from trl_learning.a3c_loss import lanes_loss
    w, r, cfg, bootstrap = _one_rollout(monkeypatch, case, 'custom')
    terms = {}
    lanes_loss(w.local, [r], [w.rewards(r)], cfg, terms)
    R = expected_returns(LOSS_TASK[:T], 0.0 if case == 'terminated' else bootstrap, cfg.gamma)
    values = VALUES[LOSS_IDS[:T]]
    logps = [log_softmax(LOGITS[k]) for k in LOSS_IDS[:T]]
    policy = sum(-lp[a] * (R[t] - values[t]) for t, (lp, a) in enumerate(zip(logps, r.actions)))
    value = sum(0.5 * (R[t] - values[t]) ** 2 for t in range(T))
    entropy = sum(-(np.exp(lp) * lp).sum() for lp in logps)
    assert terms == pytest.approx({'policy_loss': policy / T, 'value_loss': value / T, 'entropy': entropy / T,
                                   'entropy_coef': cfg.entropy_coef}, rel=1e-5, abs=1e-6)
    w.note_loss({'policy_loss': 1.0, 'value_loss': 2.0, 'entropy': 3.0})
    w.note_loss({'policy_loss': 3.0, 'value_loss': 4.0, 'entropy': 5.0})
    assert w.episode_updates == 2 and w.episode_loss == {'policy_loss': 4.0, 'value_loss': 6.0, 'entropy': 8.0}
