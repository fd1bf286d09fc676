"""Spy tests of run_curriculum's wiring, per variant: which starts each phase trains on, which phases get the
tendency hint, when the tendency is updated, and the x of Eq. 4 the loop asks the phase administrator for
(before and after a resume). Pure Python: a scripted 1-D chain, a recording trainer, a recording tendency.

The chain makes every phase's start set fresh: P_1 = SampleNearby(s^g) = {1001 .. 1000 + K}, and every random
walk lands on the next cell of a countdown, so P_{i+1} holds K cells never seen before, disjoint from every
earlier P_j, and the curriculum reaches P_task = {0} after a known number of extensions. A replayed start can
then be told apart from a current one by its value alone.
"""
import math

import numpy as np
import pytest

from trl_learning.curriculum_api import Episode, PhaseTraining
from trl_learning.trl_config import TRLConfig
from trl_learning.trl_loop import ResumePoint, run_curriculum

K = 4
X_MAX = 100  # large, so that Eq. 4's x differs for N's a few iterations apart


class CountdownChain:
    """CurriculumEnv: int states; the n-th random walk of the run returns `countdown - n` (its length recorded)."""

    def __init__(self, countdown):
        self.next = countdown
        self.walks = []  # (from state, steps) per random walk

    def goal_state(self):
        return 1000

    def task_start_states(self):
        return [0]

    def sample_nearby(self, state, count, rng):
        return [state + 1 + i for i in range(count)]

    def random_walk(self, state, steps, rng):
        self.walks.append((state, steps))
        reached, self.next = self.next, self.next - 1
        return reached

    def state_vector(self, state):
        return np.array([float(state)])


class RecordingTrainer:
    """Trainer: records every train_phase call; N_i comes from a script; every candidate has SuccessRate 0.5
    (inside (alpha, beta)) unless `rate_fn` says otherwise. Each phase returns two labelled episodes whose
    observations carry the phase's call number, so the tendency spy can tell which phase they came from."""

    def __init__(self, iterations, log=None, rate_fn=None):
        self.iterations = list(iterations)
        self.calls = []   # (start_states, hint_fn)
        self.log = log if log is not None else []
        self.rate_fn = rate_fn or (lambda trainer, state: 0.5)

    def train_phase(self, start_states, hint_fn, mastery_threshold):
        call = len(self.calls) + 1
        self.calls.append((list(start_states), hint_fn))
        self.log.append(('train', call))
        if hint_fn is not None:  # a hint function handed to the trainer must work on observations
            hint_fn(np.zeros((3, 2)))
        episodes = [Episode(observations=np.array([[call, 0.0], [call, 1.0]]), success=True),
                    Episode(observations=np.array([[call, 2.0]]), success=False)]
        n = self.iterations.pop(0) if self.iterations else 1
        return PhaseTraining(iterations=n, mastered=True, episodes=episodes)

    def success_rate(self, state, rollouts):
        return self.rate_fn(self, state)


class RecordingTendency:
    def __init__(self, log):
        self.log = log
        self.hint_calls = 0

    def add_episode(self, observations, success):
        self.log.append(('add', int(np.asarray(observations)[0, 0]), len(observations), bool(success)))

    def update(self):
        self.log.append(('update',))

    def hints(self, observations):
        self.hint_calls += 1
        return np.zeros(len(observations))

    @property
    def held_observations(self):
        return 0


def _run(variant, extensions=4, iterations=(), rate_fn=None, countdown=None, **kw):
    cfg = TRLConfig(variant=variant, phase_size=K, max_walk_steps=X_MAX, seed=0, max_phases=50, **kw)
    log = []
    env = CountdownChain(K * extensions - 1 if countdown is None else countdown)
    trainer = RecordingTrainer(iterations, log, rate_fn)
    tendency = RecordingTendency(log)  # given to every variant: only 'trl' may use it
    points = []
    result = run_curriculum(env, trainer, cfg, tendency=tendency, record_states=True,
                            on_checkpoint=lambda p: points.append((p, env.next)))
    return result, trainer, tendency, log, env, points


def _phase_sets(result):
    return [list(p.states) for p in result.phases]


# ----------------------------------------------------------------------------------------------- start states

def test_the_scripted_chain_gives_disjoint_phases_ending_at_the_task_start():
    result, trainer, *_ = _run('plain')
    sets = _phase_sets(result)
    assert result.status == 'done' and [p.source for p in result.phases] == ['goal'] + ['extension'] * 4
    assert sets[0] == [1001, 1002, 1003, 1004] and sets[1] == [15, 14, 13, 12] and sets[-1] == [3, 2, 1, 0]
    assert len(set().union(*map(set, sets))) == K * len(sets)
    assert len(trainer.calls) == len(sets)


@pytest.mark.parametrize('variant', ['trl', 'plain'])
def test_trl_and_plain_train_each_phase_on_its_own_start_set_only(variant):
    # catches: TRL (or plain) given RCG's replay (keeps_history true for it), or trained on another phase's set
    result, trainer, *_ = _run(variant)
    assert [starts for starts, _ in trainer.calls] == _phase_sets(result)
    assert all(p.training_starts == p.size == K and p.history_size == 0 for p in result.phases)


@pytest.mark.parametrize('fraction,replayed', [(0.5, 4), (0.2, 1), (0.6, 6)])
def test_rcg_trains_on_the_current_phase_plus_a_replay_of_earlier_phases(fraction, replayed):
    # catches: RCG replaying the current phase (history extended before training, picks from `states`),
    # replaying only the last phase, or a replay share other than rcg_replay_fraction
    result, trainer, *_ = _run('rcg', rcg_replay_fraction=fraction)
    sets = _phase_sets(result)
    assert trainer.calls[0][0] == sets[0]  # phase 1: no history yet, nothing to replay
    from_before_last = 0
    for i in range(1, len(sets)):
        starts, current = trainer.calls[i][0], sets[i]
        earlier = set().union(*map(set, sets[:i]))
        own = [s for s in starts if s in current]
        replay = [s for s in starts if s not in current]
        assert sorted(own) == sorted(current), f'phase {i + 1}: each current start once, no current replayed'
        assert len(replay) == replayed == round(fraction / (1 - fraction) * K)
        assert set(replay) <= earlier, f'phase {i + 1}: replayed {replay} not from P_1 .. P_{i}'
        assert result.phases[i].training_starts == K + replayed
        assert result.phases[i].history_size == K * (i + 1)
        before_last = set().union(*map(set, sets[:i - 1]))
        from_before_last += sum(s in before_last for s in replay)
    if replayed >= K:  # enough draws that some come from before the last phase (seeded: deterministic)
        assert from_before_last > 0  # the history is every earlier phase, not just the last one


def test_rcg_replay_share_matches_the_configured_fraction():
    for fraction in (0.2, 0.5, 0.6):
        result, trainer, *_ = _run('rcg', rcg_replay_fraction=fraction)
        shares = [(p.training_starts - p.size) / p.training_starts for p in result.phases[1:]]
        assert shares == pytest.approx([fraction] * len(shares))


# ------------------------------------------------------------------------------------------ hints and tendency

def test_trl_hints_every_phase_but_the_first():
    # catches: TRL never passing hints; phase 1 already hinted (Alg. 1: environment reward alone)
    result, trainer, tendency, *_ = _run('trl')
    hints = [hint for _, hint in trainer.calls]
    assert hints[0] is None
    assert all(h is not None and h == tendency.hints for h in hints[1:]) and len(hints) == 5
    assert tendency.hint_calls == len(hints) - 1


@pytest.mark.parametrize('variant', ['rcg', 'plain'])
def test_rcg_and_plain_get_no_hints_and_leave_the_tendency_alone(variant):
    # catches: the hint or the tendency update wired for every variant (uses_tendency check dropped)
    result, trainer, tendency, log, *_ = _run(variant)
    assert all(hint is None for _, hint in trainer.calls)
    assert tendency.hint_calls == 0
    assert log == [('train', i) for i in range(1, len(result.phases) + 1)]


def test_trl_updates_the_tendency_after_each_phase_with_that_phase_s_episodes():
    # catches: no update, an update before the phase's episodes are added, episodes of another phase, the
    # success label lost, or an update skipped for phase 1 (Alg. 1: "collect trajectories & train T")
    result, trainer, tendency, log, *_ = _run('trl')
    expected = []
    for i in range(1, len(result.phases) + 1):
        expected += [('train', i), ('add', i, 2, True), ('add', i, 1, False), ('update',)]
    assert log == expected


def test_a_resumed_trl_run_hints_its_first_phase():
    # the resumed run's first phase is phase phases_done + 1 > 1: it is hinted (a resume is not a phase 1)
    log = []
    trainer = RecordingTrainer([5, 5], log)
    cfg = TRLConfig(phase_size=K, max_walk_steps=X_MAX)
    result = run_curriculum(CountdownChain(K - 1), trainer, cfg, tendency=RecordingTendency(log),
                            resume=ResumePoint(2, [20, 21], 7.0, [6.0], []))
    assert result.status == 'done' and result.phases[0].index == 3
    assert trainer.calls[0][1] is not None


# -------------------------------------------------------------------------------------------- Eq. 4 via the loop

N = [10, 12, 9, 11, 10]


def _eq4(n_i, earlier):
    """x_i = ceil(x_max / (1 + e^(N_i - mean(N_1 .. N_{i-1})))); mean := N_i for the first phase."""
    mean = sum(earlier) / len(earlier) if earlier else n_i
    return max(1, math.ceil(X_MAX / (1 + math.exp(n_i - mean))))


def test_eq4_hand_values():
    # by hand: 100/2 = 50; 100/(1+e^2) = 11.9; 100/(1+e^-2) = 88.1; 100/(1+e^(2/3)) = 33.9; 100/(1+e^-0.5) = 62.2
    assert [_eq4(N[i], N[:i]) for i in range(4)] == [50, 12, 89, 34]
    assert _eq4(N[4], N[:4]) == 63


@pytest.mark.parametrize('variant', ['trl', 'rcg', 'plain'])
def test_each_extension_walks_the_eq4_step_size_of_the_phase_before(variant):
    # catches: the loop's own N_i fed into the mean (27 instead of 12 after phase 2), N_{i-1} used for N_i, or
    # earlier N's not kept
    result, trainer, _, _, env, _ = _run(variant, iterations=N)
    assert [p.iterations for p in result.phases] == N
    assert [p.step_size for p in result.phases] == [0, 50, 12, 89, 34]
    steps = [s for _, s in env.walks]
    assert steps == [50] * K + [12] * K + [89] * K + [34] * K   # every walk of extension i has length x_i


def test_checkpoints_carry_n_i_and_the_earlier_ns():
    result, *_, points = _run('trl', iterations=N)
    assert [(p.phases_done, p.n_i, p.earlier_n) for p, _ in points] == \
           [(i + 1, float(N[i]), [float(n) for n in N[:i]]) for i in range(5)]
    assert points[2][0].current == result.phases[2].states


@pytest.mark.parametrize('at', [1, 2, 3])
def test_a_resumed_run_walks_the_same_eq4_step_sizes(at):
    # catches: a resume that forgets N_i (x = 100 after phase 3) or the earlier N's (x = 50), or restarts the mean
    full, _, _, _, env, points = _run('plain', iterations=N)
    point, countdown = points[at - 1]
    log = []
    resumed_env = CountdownChain(countdown)
    trainer = RecordingTrainer(N[at:], log)
    cfg = TRLConfig(variant='plain', phase_size=K, max_walk_steps=X_MAX, seed=0, max_phases=50)
    later = []
    resumed = run_curriculum(resumed_env, trainer, cfg, resume=point, record_states=True,
                             on_checkpoint=later.append)
    assert resumed.status == 'done'
    assert [p.step_size for p in resumed.phases] == [p.step_size for p in full.phases[at:]]
    assert [s for _, s in resumed_env.walks][0] == _eq4(N[at - 1], N[:at - 1])
    # and the resumed run's own checkpoints go on with the whole N history
    assert later[-1].earlier_n == [float(n) for n in N[:-1]] and later[-1].n_i == float(N[-1])


def test_a_retry_adds_its_iterations_to_n_i_and_not_to_the_earlier_ns():
    # extension 2 finds only too-hard candidates and fails: P_2 is trained again (N = 1), N_2 = 12 + 1 = 13
    def rate(trainer, state):
        return 0.0 if len(trainer.calls) == 2 else 0.5
    budget = 10 * K
    result, trainer, _, _, env, points = _run('plain', iterations=[10, 12, 1, 9], rate_fn=rate,
                                              countdown=K * 3 - 1 + budget)
    assert [p.source for p in result.phases] == ['goal', 'extension', 'retry', 'extension', 'extension']
    assert result.phases[2].step_size == 12                                   # the failed extension's x
    assert result.phases[3].step_size == _eq4(13, [10]) == 5                  # ceil(100 / (1 + e^3))
    assert result.phases[4].step_size == _eq4(9, [10, 13]) == 93              # mean(10, 13) = 11.5
    assert (points[2][0].n_i, points[2][0].earlier_n) == (13.0, [10.0])


def test_rcg_with_a_replay_fraction_of_zero_replays_nothing():
    # bug found (issue 17): `max(1, n_old)` replayed one old start per phase even at rcg_replay_fraction = 0,
    # which TRLConfig allows and documents as the share of replayed starts. The history is still kept.
    result, trainer, *_ = _run('rcg', rcg_replay_fraction=0.0)
    assert [starts for starts, _ in trainer.calls] == _phase_sets(result)
    assert [p.history_size for p in result.phases] == [K * i for i in range(1, len(result.phases) + 1)]


def test_rcg_replays_at_least_one_old_start_for_a_small_fraction():
    # 0.05 / 0.95 * 4 rounds to 0: the loop still replays one (its documented floor)
    result, trainer, *_ = _run('rcg', rcg_replay_fraction=0.05)
    assert all(p.training_starts == K + 1 for p in result.phases[1:])
