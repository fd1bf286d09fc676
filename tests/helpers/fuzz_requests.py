"""A seeded stream of malformed requests for the trl-ros services (tests/test_service_fuzz.py).

Every case is built to be refused, or else is classified: `expect` says what the answer must be.
- 'refuse': success = false, nothing changes.
- 'accept': a request that is valid by the interface (GetState has no fields, SampleStart's worker_id is free-form)
  and changes nothing that the test compares.
- 'cached': the request_id of an earlier request to the same service, with other content: the server answers
  from its ReplyCache (the first answer again, a refusal included) and acts on nothing.
`request_id` is sent as is (None: the client draws a fresh one); `refused_outcomes` is what the case adds to the
curriculum's PhaseStatus.refused_outcomes. No case is sent with content that a node would act on.
"""
import dataclasses
import math
import random
from typing import List, Optional

import numpy as np
from geometry_msgs.msg import Pose, Twist
from sensor_msgs.msg import Image
from trl_msgs.action import TrainTendency
from trl_msgs.msg import Action, KeyframeSet, LabelledEpisode, Observation, TaskState
from trl_msgs.srv import (EvaluateTendency, GetState, ReportOutcome, Reset, SampleStart, SetKeyframes, SetState,
                          Step, SubmitEpisodes)

HUGE = 10_000                      # characters of a "huge" string
UINT32_MAX, UINT64_MAX = (1 << 32) - 1, (1 << 64) - 1
INT32_MIN, INT32_MAX = -(1 << 31), (1 << 31) - 1
NON_FINITE = (math.nan, math.inf, -math.inf)


class Plan:
    """Seeded choices that cover every option: for each `key`, the first len(options) picks are the options in a
    shuffled order, later ones random. So any seed sends every category (and every listed special value) at least
    once, given as many requests as options."""

    def __init__(self, rng: random.Random):
        self.rng = rng
        self._queues = {}

    def cover(self, key: str, options):
        options = list(options)
        queue = self._queues.get(key)
        if queue is None:
            queue = self._queues[key] = self.rng.sample(range(len(options)), len(options))
        return options[queue.pop() if queue else self.rng.randrange(len(options))]

    def kind(self, key: str, n: int) -> int:
        return self.cover(key, range(n))

    # the random.Random calls used for what need not be covered
    def __getattr__(self, name):
        return getattr(self.rng, name)


@dataclasses.dataclass
class Case:
    service: str                   # key of the endpoint: 'sim/step', 'tendency/train', 'curriculum/report' ...
    label: str                     # what is wrong with it (named in failures)
    request: object                # a service request, or a TrainTendency.Goal for 'tendency/train'
    expect: str = 'refuse'         # 'refuse' | 'accept' | 'cached'
    request_id: Optional[int] = None
    refused_outcomes: int = 0


@dataclasses.dataclass
class Context:
    """What the generator must know of the nodes under test."""

    walls: List[tuple]             # wall cells of the fuzzed maze
    free: List[tuple]              # free cells of the fuzzed maze
    maze_size: int
    max_steps: int                 # the maze's episode limit (steps must be in [0, max_steps))
    obs_shape: tuple               # the tendency node's (height, width), mono8
    max_request_observations: int  # the tendency node's cap
    max_keyframes: int             # the curriculum node's cap
    phase: int                     # the curriculum's (and so the tendency node's) current phase
    reset_id: int                  # request_id of the reset before the fuzz (answered, cached)
    report_id: int                 # request_id of the valid report before the fuzz (answered, cached)
    reported_ticket: tuple         # (start_id, phase_index) reported before the fuzz
    open_ticket: tuple             # (start_id, phase_index) handed out, not reported (wrong-phase reports use it)
    keyframe_template: TaskState   # a valid keyframe (the driver's state layout)


def _huge(rng, n=HUGE):
    return ''.join(rng.choice('abcdefghijklmnopqrstuvwxyz_/') for _ in range(n))


def _weird_name(rng):
    return rng.choice([_huge(rng), '', ' ', 'row ', 'ROW', 'r\x00w', 'rów', 'x' * 300, _huge(rng, 2000)])


# ------------------------------------------------------------------------------------------------ images
def _image(height, width, encoding, data: bytes, step=None) -> Image:
    img = Image(height=height, width=width, encoding=encoding, is_bigendian=0)
    img.step = width if step is None else step
    img.data = data
    return img


def mono8_observation(shape, value: int = 0) -> Observation:
    """A valid Maze-code observation of `shape` (height, width), every cell `value` (mod 5)."""
    h, w = shape
    return Observation(image=_image(h, w, 'mono8', bytes([value % 5]) * (h * w)))


def valid_observation(ctx: Context, value: int = 0) -> Observation:
    return mono8_observation(ctx.obs_shape, value)


def bad_observation(rng, ctx: Context):
    """(label, an Observation the tendency node must refuse)."""
    h, w = ctx.obs_shape
    kind = rng.kind('observation', 8)
    if kind == 0:
        enc = rng.cover('encoding', ['rgb8', '32FC1', 'bgr8', 'mono16', '', 'MONO8', 'mono8 ', _huge(rng)])
        size = {'rgb8': 3, 'bgr8': 3, '32FC1': 4, 'mono16': 2}.get(enc, 1) * h * w
        return f'encoding {enc[:20]!r}', Observation(image=_image(h, w, enc, bytes(size)))
    if kind == 1:
        hh, ww = rng.cover('image shape', [(h - 1, w - 1), (h, w + 1), (h + 1, w), (h * w, 1), (1, h * w), (0, 0),
                                           (1, 1), (2 * h, 2 * w)])
        return f'shape {hh} x {ww}', Observation(image=_image(hh, ww, 'mono8', bytes(hh * ww)))
    if kind == 2:
        n = rng.cover('data length', [0, h * w - 1, h * w + 1, 2 * h * w, 10_000])
        return f'{n} data bytes for {h} x {w}', Observation(image=_image(h, w, 'mono8', bytes(n)))
    if kind == 3:
        hh, ww = rng.choice([(UINT32_MAX, UINT32_MAX), (UINT32_MAX, 1), (1 << 16, 1 << 16)])
        return f'header {hh} x {ww}', Observation(image=_image(hh, ww, 'mono8', bytes(h * w)))
    if kind == 4:  # depth with NaN / inf where codes are wanted
        arr = np.full((h, w), rng.choice(NON_FINITE), dtype=np.float32)
        return 'non-finite 32FC1', Observation(image=_image(h, w, '32FC1', arr.tobytes(), step=4 * w))
    if kind == 5:  # rgb with the byte count of mono8
        return 'rgb8 with mono8 bytes', Observation(image=_image(h, w, 'rgb8', bytes(h * w), step=3 * w))
    if kind == 6:  # the right bytes, a row length that disagrees with them
        step = rng.cover('image step', [0, w - 1, w + 1, 2 * w, UINT32_MAX])
        return f'step {step} for rows of {w} bytes', Observation(image=_image(h, w, 'mono8', bytes(h * w), step=step))
    return 'no image', Observation()


# ------------------------------------------------------------------------------------------------ sim_node
def _extras(names, values) -> TaskState:
    s = TaskState()
    s.extra_names, s.extra_values = list(names), [float(v) for v in values]
    return s


def bad_state(rng, ctx: Context):
    """(label, a TaskState the fuzzed maze must refuse)."""
    r, c = rng.choice(ctx.free)
    names, values = ['row', 'col', 'steps'], [r, c, 0]
    kind = rng.kind('state', 15)
    if kind == 0:
        i = rng.randrange(3)
        values[i] = rng.choice(NON_FINITE)
        return f'{names[i]} = {values[i]}', _extras(names, values)
    if kind == 1:
        return 'fewer values than names', _extras(names, values[:rng.randrange(3)])
    if kind == 2:
        return 'more values than names', _extras(names, values + [0.0] * rng.randint(1, 50))
    if kind == 3:
        bad = _weird_name(rng)
        if rng.random() < 0.5:
            return f'unknown extra name ({len(bad)} chars)', _extras(names + [bad], values + [0])
        names[rng.randrange(3)] = bad
        return f'unknown extra name in place ({len(bad)} chars)', _extras(names, values)
    if kind == 4:
        dup = rng.choice(names)
        return f'duplicate {dup}', _extras(names + [dup], values + [values[names.index(dup)]])
    if kind == 5:
        keep = rng.choice([['col', 'steps'], ['row', 'steps'], ['steps'], []])
        return f'missing row/col: {keep}', _extras(keep, [0.0] * len(keep))
    if kind == 6:
        i = rng.randrange(3)
        values[i] = values[i] + rng.choice([0.5, 0.25, 1e-9, -0.5])
        return f'{names[i]} not an integer', _extras(names, values)
    if kind == 7:
        i = rng.randrange(2)
        values[i] = rng.cover('cell', [-1, ctx.maze_size, 100, -1e18, 1e300, -(1 << 40), 2 ** 53])
        return f'{names[i]} = {values[i]} outside', _extras(names, values)
    if kind == 8:
        wr, wc = rng.choice(ctx.walls)
        return f'wall cell [{wr}, {wc}]', _extras(names, [wr, wc, 0])
    if kind == 9:
        values[2] = rng.cover('steps', [-1, ctx.max_steps, ctx.max_steps + 1, 1e12, -1e12])
        return f'steps = {values[2]}', _extras(names, values)
    if kind == 10:
        s = _extras(names, values)
        n = rng.randint(1, 3)
        s.joints.name = [rng.choice(['shoulder_pan_joint', _huge(rng), 'j'])] * n
        s.joints.position = [0.0] * n
        return 'joints in a maze state', s
    if kind == 11:
        s = _extras(names, values)
        n = rng.randint(1, 3)
        s.object_names = [rng.choice(['cube', _huge(rng)]) for _ in range(n)]
        s.object_poses = [Pose() for _ in range(rng.choice([n, n - 1, n + 1]))]
        if rng.random() < 0.5:
            s.object_twists = [Twist() for _ in range(n + 1)]
        return 'objects in a maze state', s
    if kind == 12:
        s = _extras(names, values)
        s.joints.name, s.joints.position = ['a', 'b'], [rng.choice(NON_FINITE)]
        return 'joint names and positions disagree', s
    if kind == 13:
        names[rng.randrange(3)] = _huge(rng)
        return f'extra name of {HUGE} chars', _extras(names, values)
    return 'empty state', TaskState()


def sim_cases(rng, ctx: Context, n_step=35, n_set=45, n_get=10, n_reset=10) -> List[Case]:
    first = []   # refusals whose request_id is replayed later (sent first)
    step_id, set_id = rng.getrandbits(63) | 1, rng.getrandbits(63) | 1
    first.append(Case('sim/step', 'action 9 (its id is replayed)', Step.Request(action=Action(discrete=9)),
                      request_id=step_id))
    first.append(Case('sim/set_state', 'wall cell (its id is replayed)',
                      SetState.Request(state=_extras(['row', 'col'], list(ctx.walls[0]))), request_id=set_id))
    cases = []
    for _ in range(n_step):
        kind = rng.kind('step', 6)
        if kind == 0:
            a = rng.cover('discrete', [4, 5, 8, 100, INT32_MAX, -1, -2, INT32_MIN])
            cases.append(Case('sim/step', f'discrete {a}', Step.Request(action=Action(discrete=a))))
        elif kind == 1:
            a = rng.choice([rng.randint(4, INT32_MAX), rng.randint(INT32_MIN, -1)])
            cases.append(Case('sim/step', f'discrete {a}', Step.Request(action=Action(discrete=a))))
        elif kind in (2, 3):
            values = rng.cover('continuous', [[math.nan], [math.inf, -math.inf], [rng.uniform(-1, 1)],
                                              [rng.uniform(-1e6, 1e6)] * rng.randint(2, 6), [0.0] * 1000, [1e308]])
            discrete = -1 if kind == 2 else rng.randrange(4)  # a valid index with a continuous command too
            cases.append(Case('sim/step', f'continuous {len(values)} values, discrete {discrete}',
                              Step.Request(action=Action(discrete=discrete, continuous=values))))
        elif kind == 4:  # a valid action under the id of a refused step: the refusal again, nothing moves
            cases.append(Case('sim/step', 'valid action, replayed id of a refused step',
                              Step.Request(action=Action(discrete=rng.randrange(4))), 'cached', step_id))
        else:  # the id of the reset before the fuzz, reused on ~/step (crashed the node: one cache for all)
            cases.append(Case('sim/step', "bad action under the reset's request_id",
                              Step.Request(action=Action(discrete=rng.choice([-1, 4, 1000]))),
                              request_id=ctx.reset_id))
    for _ in range(n_set):
        if rng.random() < 0.1:
            r, c = rng.choice(ctx.free)
            cases.append(Case('sim/set_state', 'valid state, replayed id of a refused set_state',
                              SetState.Request(state=_extras(['row', 'col', 'steps'], [r, c, 0])), 'cached',
                              set_id))
        elif rng.random() < 0.1:
            label, state = bad_state(rng, ctx)
            cases.append(Case('sim/set_state', f"{label}, under the reset's request_id",
                              SetState.Request(state=state), request_id=ctx.reset_id))
        else:
            label, state = bad_state(rng, ctx)
            cases.append(Case('sim/set_state', label, SetState.Request(state=state)))
    for _ in range(n_get):
        cases.append(Case('sim/get_state', 'empty request (valid: GetState has no fields)', GetState.Request(),
                          'accept'))
    for _ in range(n_reset):  # Reset has no field that can be malformed: the id of an answered reset, replayed
        cases.append(Case('sim/reset', 'replayed id of the reset before the fuzz, other seed',
                          Reset.Request(use_seed=rng.random() < 0.5, seed=rng.randint(0, UINT32_MAX)), 'cached',
                          ctx.reset_id))
    return first, cases


# ------------------------------------------------------------------------------------------------ tendency_node
def _episode(ctx, observations, phase=None, success=None) -> LabelledEpisode:
    return LabelledEpisode(phase_index=ctx.phase if phase is None else phase, success=bool(success),
                           observations=list(observations))


def tendency_cases(rng, ctx: Context, n_eval=45, n_submit=45, n_train=10):
    cap = ctx.max_request_observations
    submit_id = rng.getrandbits(63) | 1
    first = [Case('tendency/submit', 'no episodes (its id is replayed)', SubmitEpisodes.Request(),
                  request_id=submit_id)]
    cases = []
    for _ in range(n_eval):
        kind = rng.kind('evaluate', 4)
        if kind == 0:
            cases.append(Case('tendency/evaluate', 'no observations', EvaluateTendency.Request()))
        elif kind == 1:
            n = cap + rng.choice([1, 2, rng.randint(3, 40)])
            cases.append(Case('tendency/evaluate', f'{n} observations (cap {cap})', EvaluateTendency.Request(
                observations=[valid_observation(ctx, rng.randrange(5)) for _ in range(n)])))
        else:
            label, bad = bad_observation(rng, ctx)
            batch = [valid_observation(ctx, rng.randrange(5)) for _ in range(rng.randint(0, 10))]
            at = rng.randint(0, len(batch))
            batch.insert(at, bad)
            cases.append(Case('tendency/evaluate', f'observation {at}: {label}',
                              EvaluateTendency.Request(observations=batch)))
    for _ in range(n_submit):
        kind = rng.kind('submit', 8)
        good = [valid_observation(ctx, rng.randrange(5)) for _ in range(rng.randint(1, 6))]
        if kind == 0:
            cases.append(Case('tendency/submit', 'no episodes', SubmitEpisodes.Request()))
        elif kind == 1:
            cases.append(Case('tendency/submit', 'an episode with no observations',
                              SubmitEpisodes.Request(episodes=[_episode(ctx, good), _episode(ctx, [])])))
        elif kind == 2:
            per = cap // 3 + 1
            cases.append(Case('tendency/submit', f'3 x {per} observations (cap {cap})', SubmitEpisodes.Request(
                episodes=[_episode(ctx, [valid_observation(ctx)] * per) for _ in range(3)])))
        elif kind == 3:
            other = rng.cover('other phase', [0, ctx.phase + 1, ctx.phase + 7, UINT32_MAX])
            eps = [_episode(ctx, good), _episode(ctx, good, phase=other)]
            rng.shuffle(eps)
            cases.append(Case('tendency/submit', f'phases {ctx.phase} and {other} mixed',
                              SubmitEpisodes.Request(episodes=eps)))
        elif kind == 4:
            phase = rng.cover('submit phase', [0, ctx.phase + 1, ctx.phase + 2, 1000, UINT32_MAX])
            cases.append(Case('tendency/submit', f'phase {phase} (the curriculum is in {ctx.phase})',
                              SubmitEpisodes.Request(episodes=[_episode(ctx, good, phase=phase, success=True)])))
        elif kind in (5, 6):
            label, bad = bad_observation(rng, ctx)
            broken = list(good)
            broken.insert(rng.randint(0, len(broken)), bad)
            eps = [_episode(ctx, good, success=True), _episode(ctx, broken)]
            rng.shuffle(eps)
            cases.append(Case('tendency/submit', f'one bad observation: {label}',
                              SubmitEpisodes.Request(episodes=eps)))
        else:  # a valid episode under the id of a refused submit: the refusal again, nothing is stored
            cases.append(Case('tendency/submit', 'valid episode, replayed id of a refused submit',
                              SubmitEpisodes.Request(episodes=[_episode(ctx, good, success=True)]), 'cached',
                              submit_id))
    for _ in range(n_train):
        # the curriculum's phase holds nothing (every submit is refused): no goal has anything to train on
        phase = rng.cover('train phase', [0, ctx.phase, ctx.phase + 1, ctx.phase + 5, UINT32_MAX])
        cases.append(Case('tendency/train', f'goal phase {phase}, nothing held', TrainTendency.Goal(phase_index=phase)))
    return first, cases


# ------------------------------------------------------------------------------------------------ curriculum_node
def _keyframe(ctx: Context, **changes) -> TaskState:
    t = ctx.keyframe_template
    s = _extras(t.extra_names, t.extra_values)
    for key, value in changes.items():
        setattr(s, key, value)
    return s


def bad_keyframe(rng, ctx: Context):
    t = ctx.keyframe_template
    names, values = list(t.extra_names), list(t.extra_values)
    kind = rng.kind('keyframe', 9)
    if kind == 0:
        i = rng.randrange(len(values))
        values[i] = rng.choice(NON_FINITE)
        return f'{names[i]} non-finite', _extras(names, values)
    if kind == 1:
        return 'names and values disagree', _extras(names, values[:-1])
    if kind == 2:
        bad = _weird_name(rng)
        names[rng.randrange(len(names))] = bad
        return f'unknown extra name ({len(bad)} chars)', _extras(names, values)
    if kind == 3:
        return 'duplicate extra name', _extras(names + [names[0]], values + [values[0]])
    if kind == 4:
        s = _extras(names, values)
        s.joints.name, s.joints.position = ['shoulder_pan_joint'], [0.0]
        return 'joints in a maze keyframe', s
    if kind == 5:
        wr, wc = rng.choice(ctx.walls)
        return f'wall cell [{wr}, {wc}]', _extras(names, [wr, wc] + values[2:])
    if kind == 6:
        return 'outside the maze', _extras(names, [rng.choice([-1, ctx.maze_size, 1e15]), values[1]] + values[2:])
    if kind == 7:
        return 'non-integer cell', _extras(names, [values[0] + 0.5] + values[1:])
    names[rng.randrange(len(names))] = _huge(rng)
    return f'extra name of {HUGE} chars', _extras(names, values)


def curriculum_cases(rng, ctx: Context, n_sample=15, n_report=55, n_keys=30):
    cases = []
    for _ in range(n_sample):
        worker = rng.cover('worker', ['', 't', _huge(rng), 'wörker\n\t', '\x00' * 5, _huge(rng, 300)])
        cases.append(Case('curriculum/sample', f'worker_id of {len(worker)} chars (free-form: valid)',
                          SampleStart.Request(worker_id=worker), 'accept'))
    reported, (open_id, open_phase) = ctx.reported_ticket, ctx.open_ticket
    for _ in range(n_report):
        kind = rng.kind('report', 6)
        success, steps = rng.random() < 0.8, rng.choice([0, 1, 50, UINT32_MAX])
        if kind <= 1:  # made up: never handed out (an unknown generation: the node's start below 2^28; or a
            #            serial far beyond those handed out)
            start_id = rng.cover('start_id', [rng.getrandbits(64), 0, UINT64_MAX, 1,
                                              open_id + (1 << 20) + rng.randrange(999),
                                              ((1 << 28) + rng.getrandbits(20)) << 32])
            phase = rng.choice([ctx.phase, 0, UINT32_MAX])
            cases.append(Case('curriculum/report', f'made-up start_id {start_id}', ReportOutcome.Request(
                start_id=start_id, phase_index=phase, success=success, steps=steps), refused_outcomes=1))
        elif kind == 2:  # a ticket that was handed out, quoted with another phase
            phase = rng.cover('ticket phase', [0, open_phase + 1, open_phase + 6, UINT32_MAX])
            cases.append(Case('curriculum/report', f'real start_id, made-up phase_index {phase}',
                              ReportOutcome.Request(start_id=open_id, phase_index=phase, success=success, steps=steps),
                              refused_outcomes=1))
        elif kind == 3:  # replayed: reported already (a fresh request_id: not a retry)
            cases.append(Case('curriculum/report', 'start_id reported already', ReportOutcome.Request(
                start_id=reported[0], phase_index=reported[1], success=True, steps=steps), refused_outcomes=1))
        elif kind == 4:  # the request_id of the report before the fuzz: its answer again, counted once
            cases.append(Case('curriculum/report', 'replayed request_id of the counted report, success true',
                              ReportOutcome.Request(start_id=reported[0], phase_index=reported[1], success=True),
                              'cached', ctx.report_id))
        else:
            cases.append(Case('curriculum/report', 'made-up start_id 0, empty request', ReportOutcome.Request(),
                              refused_outcomes=1))
    cap = ctx.max_keyframes
    for _ in range(n_keys):
        kind = rng.kind('set_keyframes', 4)
        if kind == 0:
            n_names, n_keys_ = rng.cover('names for keyframes', [(1, 0), (2, 0), (2, 1), (1, 3), (cap + 5, cap)])
            keys = [_keyframe(ctx) for _ in range(n_keys_)]
            names = [rng.choice(['k', _huge(rng, 500)]) for _ in range(n_names)]
            cases.append(Case('curriculum/set_keyframes', f'{n_names} names for {n_keys_} keyframes',
                              SetKeyframes.Request(keyframes=KeyframeSet(names=names, keyframes=keys))))
        elif kind == 1:
            n = cap + rng.choice([1, 2, rng.randint(3, 20)])
            cases.append(Case('curriculum/set_keyframes', f'{n} keyframes (cap {cap})',
                              SetKeyframes.Request(keyframes=KeyframeSet(keyframes=[_keyframe(ctx)] * n))))
        else:
            label, bad = bad_keyframe(rng, ctx)
            keys = [_keyframe(ctx) for _ in range(rng.randint(0, min(3, cap - 1)))]
            at = rng.randint(0, len(keys))
            keys.insert(at, bad)
            names = [f'k{i}' for i in range(len(keys))] if rng.random() < 0.5 else []
            cases.append(Case('curriculum/set_keyframes', f'keyframe {at}: {label}',
                              SetKeyframes.Request(keyframes=KeyframeSet(names=names, keyframes=keys))))
    return [], cases


def fuzz_cases(seed: int, ctx: Context) -> List[Case]:
    """The whole stream: the refusals whose ids are replayed first, then everything else shuffled."""
    rng = Plan(random.Random(seed))
    first, rest = [], []
    for make in (sim_cases, tendency_cases, curriculum_cases):
        f, r = make(rng, ctx)
        first += f
        rest += r
    rng.shuffle(rest)
    return first + rest
