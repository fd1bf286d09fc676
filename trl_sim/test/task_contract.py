"""The contract every trl_sim task keeps (trl_sim.task_api.Task), as a mixin of tests in the manner of dm_env's
EnvironmentTestMixin: a test class per task inherits `TaskContract`, says how to make the task and what is
particular to it (is reset randomised, how close get_state -> set_state -> step reproduces a run, how to reach a
terminal state), and gets every test below. Not collected by itself (no `Test` prefix, not a test_*.py file).

What the tests hold the tasks to, from task_api.py, mujoco_task.py, state_checks.py and the task modules:
- reset(seed): an observation of observation_spec's shape and dtype; one seed, one start state and image, on any
  instance and whatever it did before; different seeds, different starts where the start is randomised (the
  MuJoCo tasks), the one task start where it is not (the Maze: the seed is "kept for the common API");
  a seed that is not a non-negative integer is a ValueError and changes nothing.
- step(action): every valid action (int or numpy integer) gives a Step whose observation fits the spec and is
  the task's current image (observe()), whose reward_terms are finite floats with a 'task' term, whose flags are
  bools and never both true; an invalid action (-1, num_actions, 1.5, True, 'x') is a ValueError naming the range
  [0, num_actions) and changes nothing. Observations and states handed out are copies: later steps leave them be.
- the step limit: `truncated` exactly at step max_steps of a non-terminal episode, never before; a terminal step
  at the limit is `terminated` only (the limit "truncates a non-terminal episode", MujocoTask.advance).
- after the end: no task guards against stepping on (the sim node's free run and the learner reset; nothing
  refuses). Every step is judged afresh on the state it reaches: past the limit each non-terminal step is
  truncated again and the step counter goes on counting; a terminal state that the task's `hold_action` keeps
  is terminal again, with the same task reward (a reward of the state, not a one-off bonus).
- get_state -> set_state (paper Assumption 1), from a random mid-episode state and from one the task's scripted
  solver reaches (an object gripped, in contact, carried): on another instance, the same image and state vector;
  then the same actions give the same rewards, flags, images and states as the run from the state as the task
  reached it, within the task's tolerance (continuation_atol, observation_atol).
  A refused state (unknown or repeated names, wrong lengths, NaN / inf / non-numbers) is a ValueError and leaves
  get_state and the image exactly as they were.
- random_walk / sample_nearby: states of the task (same names, a step counter advanced by the walk) that
  set_state takes on a fresh instance, the same walk for the same generator.
"""
import copy
import math

import numpy as np
import pytest

from trl_sim.task_api import Step, Task, TaskState


# A bug in the contract, shared by every task: get_state at a truncated episode's end holds steps = max_steps,
# and set_state refuses steps >= max_steps (Maze.set_state, MujocoTask.check_extras; test_mujoco_set_state's
# _steps_past_the_limit wants that refusal), although state_checks says set_state must take back whatever get_state
# returned. Task.random_walk (task_api.py) does not stop at truncation, so a walk that crosses the limit returns
# such a state too. The learner is spared only because DriverEnv.fresh zeroes the counter of every state it keeps.
def _same_state(a: TaskState, b: TaskState, atol: float) -> bool:
    """Same names in the same order and state vectors within `atol` (exactly equal when atol is 0)."""
    names = [(s.joint_names, s.object_names, s.extra_names) for s in (a, b)]
    va, vb = a.vector(), b.vector()
    return names[0] == names[1] and va.shape == vb.shape and bool(np.allclose(va, vb, rtol=0.0, atol=atol)
                                                                  if atol else np.array_equal(va, vb))


def _same_image(a: np.ndarray, b: np.ndarray, atol: float) -> bool:
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if not atol:
        return bool(np.array_equal(a, b))
    return bool(np.allclose(a.astype(np.float64), b.astype(np.float64), rtol=0.0, atol=atol))


class TaskContract:
    """Mixin: subclass it beside nothing else (pytest collects the subclass) and define make_object_under_test."""

    # ---------------------------------------------------------------------------- what a subclass says
    randomised_reset = True      # does reset(seed) draw the start from the seed?
    continuation_atol = 0.0      # state-vector tolerance after set_state + the same actions (0: bit for bit)
    observation_atol = 0.0       # image tolerance for the same (in the observation's unit: depth metres, codes)
    short_max_steps = 5          # the limit for the truncation tests: no episode can end sooner
    mid_episode_steps = 6        # random steps into an episode for the "mid-episode" states
    continuation_steps = 10      # actions replayed after set_state
    step_counter = 'steps'       # the extra counting the episode's steps
    terminal_reward = 1.0        # the task reward of the terminal state reach_termination reaches
    hold_action = 0              # an action that keeps that terminal state terminal
    scripted_steps = 0           # steps of scripted_action from reset(seed=2) to the "scripted" state

    def make_object_under_test(self, max_steps=None) -> Task:
        """A new task instance (max_steps None: the task's default)."""
        raise NotImplementedError

    def scripted_action(self, task: Task) -> int:
        """The task's scripted solver: the "scripted" state is where it is after scripted_steps steps, a state a
        random walk rarely reaches (an object held, in contact), for the get_state / set_state tests."""
        raise NotImplementedError

    def scripted_state_is_reached(self, task: Task) -> bool:
        """Is `task` in the state scripted_steps was chosen for (a subclass checks its gripper, its magnet)?"""
        return True

    def reach_termination(self, task: Task) -> Step:
        """Drive `task` (any state) into a terminal state of reward `terminal_reward`; return that terminal Step."""
        raise NotImplementedError

    # ---------------------------------------------------------------------------- helpers
    def _check_observation(self, task: Task, obs) -> None:
        spec = task.observation_spec
        assert isinstance(obs, np.ndarray), f'observation is a {type(obs).__name__}, not an ndarray'
        assert obs.shape == tuple(spec.shape), f'observation shape {obs.shape}, spec says {tuple(spec.shape)}'
        assert obs.dtype == np.dtype(spec.dtype), f'observation dtype {obs.dtype}, spec says {spec.dtype}'
        if obs.dtype.kind == 'f':
            assert np.isfinite(obs).all(), 'observation holds NaN or inf'

    def _check_step(self, task: Task, step) -> None:
        assert isinstance(step, Step), f'step returned a {type(step).__name__}'
        self._check_observation(task, step.observation)
        terms = step.reward_terms
        assert isinstance(terms, dict) and 'task' in terms, f'reward_terms {terms!r}: a dict with a "task" term'
        for name, value in terms.items():
            assert isinstance(name, str) and isinstance(value, float) and math.isfinite(value), \
                f'reward term {name!r} = {value!r}: must be a finite float'
        assert isinstance(step.terminated, bool) and isinstance(step.truncated, bool), \
            f'flags {step.terminated!r}, {step.truncated!r}: must be bools'
        assert not (step.terminated and step.truncated), 'terminated and truncated both true'

    def _counter(self, state: TaskState) -> float:
        return state.extra_values[state.extra_names.index(self.step_counter)]

    def _mid_episode(self, task: Task, seed: int = 3) -> TaskState:
        """Reset with `seed`, take mid_episode_steps seeded random actions (the episode still running)."""
        task.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(self.mid_episode_steps):
            step = task.step(int(rng.integers(task.action_spec.num_actions)))
            assert not (step.terminated or step.truncated), 'the mid-episode walk ended the episode: pick another'
        return task.get_state()

    def _start(self, task: Task, kind: str, seed: int) -> TaskState:
        """A running episode's state: `kind` 'random' (_mid_episode) or 'scripted' (scripted_action)."""
        if kind == 'random':
            return self._mid_episode(task, seed)
        task.reset(seed=2)
        for i in range(self.scripted_steps):
            step = task.step(self.scripted_action(task))
            assert not (step.terminated or step.truncated), f'the scripted run ended at step {i + 1}'
        assert self.scripted_state_is_reached(task), f'{self.scripted_steps} scripted steps: not the state meant'
        return task.get_state()

    def _refused_and_unchanged(self, task: Task, call, what: str, match=None) -> None:
        before, image = task.get_state(), task.observe()
        with pytest.raises(ValueError, match=match) as err:
            call()
        after = task.get_state()
        assert after == before, f'{what}: refused ({err.value}) but the state changed'
        assert _same_image(task.observe(), image, 0.0), f'{what}: refused ({err.value}) but the image changed'

    # ---------------------------------------------------------------------------- reset
    def test_reset_observation_matches_the_spec_and_is_the_current_image(self):
        task = self.make_object_under_test()
        obs = task.reset(seed=0)
        self._check_observation(task, obs)
        assert _same_image(task.observe(), obs, 0.0), 'reset returned an image other than observe() gives'

    def test_the_spec_names_episode_counters_the_state_has(self):
        task = self.make_object_under_test()
        task.reset(seed=0)
        spec = task.spec()
        assert spec.episode_counters, 'no episode counter declared: the curriculum would compare step counts'
        state = task.get_state()
        assert set(spec.episode_counters) <= set(state.extra_names), \
            f'spec counters {spec.episode_counters} not in the state extras {state.extra_names}'
        task.step(0)
        after = dict(zip(task.get_state().extra_names, task.get_state().extra_values))
        assert all(after[n] == 1 for n in spec.episode_counters), f'a counter did not count the step: {after}'

    def test_reset_with_a_seed_is_deterministic(self):
        first, second = self.make_object_under_test(), self.make_object_under_test()
        obs = first.reset(seed=11)
        rng = np.random.default_rng(0)
        for _ in range(3):  # the second instance has been used and reset with another seed: reset forgets that
            second.step(int(rng.integers(second.action_spec.num_actions)))
        second.reset(seed=12)
        second.step(0)
        assert _same_image(second.reset(seed=11), obs, 0.0), 'same seed, different start images'
        assert second.get_state() == first.get_state(), 'same seed, different start states'
        second.reset(seed=12)
        second.reset(seed=np.int64(11))  # a numpy integer is a seed too
        assert second.get_state() == first.get_state(), 'seed np.int64(11) and seed 11: different starts'

    def test_different_seeds_give_different_starts_exactly_when_reset_is_randomised(self):
        task = self.make_object_under_test()
        starts = []
        for seed in range(4):
            task.reset(seed=seed)
            starts.append(task.get_state().vector())
        pairs = [(i, j) for i in range(4) for j in range(i + 1, 4)]
        same = [(i, j) for i, j in pairs if np.array_equal(starts[i], starts[j])]
        if self.randomised_reset:
            assert not same, f'seeds {same} give the same start: reset is not randomised by its seed'
        else:
            assert len(same) == len(pairs), 'reset is documented as the fixed task start, but seeds change it'

    @pytest.mark.parametrize('seed', [-1, 1.5, 'a', True])
    def test_a_bad_seed_is_refused_and_changes_nothing(self, seed):
        task = self.make_object_under_test()
        self._mid_episode(task)
        self._refused_and_unchanged(task, lambda: task.reset(seed=seed), f'reset(seed={seed!r})',
                                    match='non-negative integer')

    # ---------------------------------------------------------------------------- step
    def test_every_valid_action_gives_a_well_formed_step(self):
        task = self.make_object_under_test()
        n = task.action_spec.num_actions
        assert n == len(task.action_spec.names) >= 1
        for a in range(n):
            for action in (a, np.int64(a)):
                task.reset(seed=0)
                step = task.step(action)
                self._check_step(task, step)
                assert _same_image(task.observe(), step.observation, 0.0), \
                    f'action {a}: the step\'s observation is not the image of the state it reached'
                assert self._counter(task.get_state()) == 1, f'action {a}: the step counter did not count it'

    def test_observations_and_states_handed_out_are_not_changed_by_later_steps(self):
        task = self.make_object_under_test()
        obs = task.reset(seed=1)
        start = task.get_state()
        kept_obs, kept_start = obs.copy(), copy.deepcopy(start)
        step = task.step(1 % task.action_spec.num_actions)
        after_one = task.get_state()
        kept_step, kept_after_one = step.observation.copy(), copy.deepcopy(after_one)
        task.set_state(start)
        start.extra_values[start.extra_names.index(self.step_counter)] = 7.0  # the caller's copy, not the task's
        assert self._counter(task.get_state()) == self._counter(kept_start), 'set_state kept the caller\'s lists'
        rng = np.random.default_rng(1)
        for _ in range(4):
            task.step(int(rng.integers(task.action_spec.num_actions)))
        assert np.array_equal(obs, kept_obs), 'a later step overwrote the observation reset returned'
        assert np.array_equal(step.observation, kept_step), 'a later step overwrote an earlier step\'s observation'
        assert np.array_equal(after_one.vector(), kept_after_one.vector()), 'a later step changed a get_state result'

    @pytest.mark.parametrize('action', [-1, 'num_actions', 1.5, True, 'x'])
    def test_an_invalid_action_is_refused_naming_the_range_and_changes_nothing(self, action):
        task = self.make_object_under_test()
        self._mid_episode(task)
        n = task.action_spec.num_actions
        action = n if action == 'num_actions' else action
        self._refused_and_unchanged(task, lambda: task.step(action), f'step({action!r})',
                                    match=rf'action .*\[0, {n}\)')

    # ---------------------------------------------------------------------------- the step limit and the end
    def test_truncated_exactly_at_max_steps(self):
        task = self.make_object_under_test(max_steps=self.short_max_steps)
        assert task.max_steps == self.short_max_steps
        for episode in range(2):  # a reset starts the count again
            task.reset(seed=episode)
            for i in range(1, self.short_max_steps + 1):
                step = task.step((i + episode) % task.action_spec.num_actions)
                self._check_step(task, step)
                assert not step.terminated, f'step {i}: terminated (pick a short_max_steps no episode beats)'
                assert step.truncated == (i == self.short_max_steps), \
                    f'step {i} of max_steps {self.short_max_steps}: truncated = {step.truncated}'

    def test_stepping_past_the_limit_truncates_every_step_and_keeps_counting(self):
        task = self.make_object_under_test(max_steps=self.short_max_steps)
        task.reset(seed=0)
        for _ in range(self.short_max_steps):
            task.step(0)
        for extra in range(1, 4):
            step = task.step(extra % task.action_spec.num_actions)
            self._check_step(task, step)
            assert step.truncated and not step.terminated, f'{extra} step(s) past the limit: not truncated'
            assert self._counter(task.get_state()) == self.short_max_steps + extra

    def test_a_terminal_state_stays_terminal_with_the_same_reward(self):
        task = self.make_object_under_test()
        step = self.reach_termination(task)
        self._check_step(task, step)
        assert step.terminated and not step.truncated
        assert step.reward_terms['task'] == self.terminal_reward
        terminal = task.get_state()
        again = task.step(self.hold_action)
        self._check_step(task, again)
        assert again.terminated and again.reward_terms['task'] == self.terminal_reward, \
            f'after the end, hold_action {self.hold_action}: terminated {again.terminated}, reward {again.reward_terms}'
        for a in range(task.action_spec.num_actions):  # any action after the end is taken, not refused
            task.set_state(terminal)
            self._check_step(task, task.step(a))

    def test_a_terminal_step_at_the_limit_is_terminated_not_truncated(self):
        task = self.make_object_under_test()
        self.reach_termination(task)
        state = task.get_state()
        state.extra_values[state.extra_names.index(self.step_counter)] = float(task.max_steps - 1)
        task.set_state(state)
        step = task.step(self.hold_action)
        assert step.terminated and not step.truncated, \
            f'terminal step number max_steps: terminated {step.terminated}, truncated {step.truncated}'

    # ---------------------------------------------------------------------------- reset to a state
    @pytest.mark.parametrize('start', ['random', 'scripted'])
    def test_get_state_then_set_state_reproduces_image_and_state(self, start):
        task = self.make_object_under_test()
        state, obs = self._start(task, start, seed=3), task.observe()
        assert _same_image(task.set_state(task.get_state()), obs, 0.0), 'set_state(get_state()) changed the image'
        assert task.get_state() == state, 'set_state(get_state()) changed the state'
        other = self.make_object_under_test()
        for seed in (5, 6, 7):  # another instance, in other states before
            other.reset(seed=seed)
            other.step(seed % other.action_spec.num_actions)
            restored = other.set_state(copy.deepcopy(state))
            self._check_observation(other, restored)
            assert _same_image(restored, obs, 0.0), f'set_state on another instance (seed {seed}): another image'
            assert _same_image(other.observe(), obs, 0.0), 'set_state returned an image other than observe() gives'
            assert _same_state(other.get_state(), state, 0.0), f'set_state on another instance (seed {seed}): ' \
                                                               f'another state'

    @pytest.mark.parametrize('start', ['random', 'scripted'])
    def test_the_same_actions_after_set_state_repeat_the_run(self, start):
        task = self.make_object_under_test()
        state = self._start(task, start, seed=4)
        rng = np.random.default_rng(4)
        original = []  # the run from the state as the task reached it, never restored
        for _ in range(self.continuation_steps):
            # random actions, or the scripted run going on: through the contacts, the grip, the carrying
            a = int(rng.integers(task.action_spec.num_actions)) if start == 'random' else self.scripted_action(task)
            original.append((a, task.step(a), task.get_state()))
        for twin_seed in (None, 9):  # on this instance, and on another one started elsewhere
            twin = task if twin_seed is None else self.make_object_under_test()
            if twin_seed is not None:
                twin.reset(seed=twin_seed)
            twin.set_state(state)
            for i, (a, step, after) in enumerate(original):
                again = twin.step(a)
                where = f'step {i} after set_state ({"same" if twin_seed is None else "another"} instance)'
                assert again.reward_terms == step.reward_terms, f'{where}: rewards {again.reward_terms}'
                assert (again.terminated, again.truncated) == (step.terminated, step.truncated), f'{where}: flags'
                assert _same_image(again.observation, step.observation, self.observation_atol), f'{where}: image'
                assert _same_state(twin.get_state(), after, self.continuation_atol), f'{where}: state'

    def _bad_states(self, task: Task, kind: str):
        """(what, state) pairs: the task's mid-episode state with one fault of `kind` each."""
        good = task.get_state()
        out = []

        def bad(what, change):
            s = copy.deepcopy(good)
            change(s)
            out.append((what, s))
        columns = {'joint': ('joint_names', 'joint_positions', 'joint_velocities'),
                   'object': ('object_names', 'object_poses', 'object_twists'),
                   'extra': ('extra_names', 'extra_values')}
        present = [(what, cols) for what, cols in columns.items() if getattr(good, cols[0])]

        def append_first(s, cols):  # the first entry once more, in every column the state fills
            for field in cols:
                if getattr(s, field):
                    getattr(s, field).append(copy.deepcopy(getattr(s, field)[0]))
        if kind == 'names':
            for what, cols in present:
                bad(f'an unknown {what}', lambda s, n=cols[0]: getattr(s, n).__setitem__(-1, 'no_such_name'))
                bad(f'a {what} named twice', lambda s, c=cols: append_first(s, c))
            bad('a joint this task lacks', lambda s: (s.joint_names.append('no_such_joint'),
                                                      s.joint_positions.append(0.0),
                                                      s.joint_velocities and s.joint_velocities.append(0.0)))
        elif kind == 'lengths':
            for what, cols in present:
                bad(f'one {what} value short', lambda s, v=cols[1]: getattr(s, v).pop())
                bad(f'one {what} value too many', lambda s, v=cols[1]: getattr(s, v).append(copy.deepcopy(
                    getattr(s, v)[0])))
            if good.joint_velocities:
                bad('one joint velocity short', lambda s: s.joint_velocities.pop())
            if good.object_poses:
                bad('a pose of 6 values', lambda s: s.object_poses[0].pop())
                bad('a pose of 8 values', lambda s: s.object_poses[0].append(0.0))
            if good.object_twists:
                bad('a twist of 5 values', lambda s: s.object_twists[0].pop())
                # (one twist short of one object is no twists at all: zero velocity, which trl_msgs allows)
                bad('one twist too many', lambda s: s.object_twists.append([0.0] * 6))
        else:  # non-finite values and non-numbers, in every value field the state has
            for value, label in ((math.nan, 'NaN'), (math.inf, 'inf'), (-math.inf, '-inf'), (None, 'None'),
                                 ('1.0', "'1.0'")):
                for field in ('joint_positions', 'joint_velocities', 'extra_values'):
                    if getattr(good, field):
                        bad(f'{field}[0] = {label}', lambda s, f=field, v=value: getattr(s, f).__setitem__(0, v))
                if good.extra_values:
                    bad(f'extra_values[-1] = {label}', lambda s, v=value: s.extra_values.__setitem__(-1, v))
                if good.object_poses:
                    bad(f'object_poses[0][2] = {label}', lambda s, v=value: s.object_poses[0].__setitem__(2, v))
                if good.object_twists:
                    bad(f'object_twists[0][5] = {label}', lambda s, v=value: s.object_twists[0].__setitem__(5, v))
        return out

    @pytest.mark.parametrize('kind', ['names', 'lengths', 'values'])
    def test_set_state_refuses_a_malformed_state_and_changes_nothing(self, kind):
        task = self.make_object_under_test()
        self._mid_episode(task)
        cases = self._bad_states(task, kind)
        assert cases, f'no {kind} faults for this task'
        for what, state in cases:
            self._refused_and_unchanged(task, lambda: task.set_state(state), f'set_state with {what}')

    # ---------------------------------------------------------------------------- the curriculum's helpers
    def test_random_walk_and_sample_nearby_give_states_set_state_takes(self):
        task = self.make_object_under_test()
        start = self._mid_episode(task)
        walked = task.random_walk(start, 3, np.random.default_rng(21))
        same_walk = task.random_walk(start, 3, np.random.default_rng(21))
        assert _same_state(walked, same_walk, self.continuation_atol), 'the same generator, a different walk'
        assert _same_state(task.random_walk(start, 0, np.random.default_rng(0)), start, 0.0), \
            'a walk of 0 steps moved'
        nearby = task.sample_nearby(start, 3, np.random.default_rng(22))
        assert isinstance(nearby, list) and len(nearby) == 3
        fresh = self.make_object_under_test()
        fresh.reset(seed=1)
        for i, state in enumerate([walked] + nearby):
            assert isinstance(state, TaskState)
            state.check_shape()
            assert (state.joint_names, state.object_names, state.extra_names) == \
                (start.joint_names, start.object_names, start.extra_names), f'walk {i}: other names'
            expected = self._counter(start) + (3 if i == 0 else 2)  # no walk here reaches a terminal state
            assert self._counter(state) == expected, f'walk {i}: counter {self._counter(state)}, not {expected}'
            self._check_observation(fresh, fresh.set_state(state))
            assert _same_state(fresh.get_state(), state, 0.0), f'walk {i}: set_state took it only in part'

    def test_the_state_at_a_truncated_end_is_taken_back(self):
        task = self.make_object_under_test(max_steps=self.short_max_steps)
        task.reset(seed=0)
        for _ in range(self.short_max_steps):
            last = task.step(0)
        assert last.truncated
        fresh = self.make_object_under_test(max_steps=self.short_max_steps)
        fresh.set_state(task.get_state())

    def test_a_random_walk_across_the_limit_gives_a_state_set_state_takes(self):
        task = self.make_object_under_test(max_steps=self.short_max_steps)
        task.reset(seed=0)
        walked = task.random_walk(task.get_state(), self.short_max_steps + 2, np.random.default_rng(5))
        self.make_object_under_test(max_steps=self.short_max_steps).set_state(walked)
