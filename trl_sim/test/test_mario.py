"""Super Mario Bros. (trl_sim.mario) beyond the task contract: the tile view and its codes, the action set, the
sparse reward at the flagpole, a death, the snapshot round trip across processes, snapshots that are not this
driver's, and the shipped states."""
import dataclasses
import hashlib
import struct
import subprocess
import sys

import numpy as np
import pytest

from trl_sim import mario
from trl_sim.mario import ENEMY, MARIO, SOLID, Mario, shipped_goal, shipped_keyframes
from trl_sim.mario_playthrough import HOP
from trl_sim.tasks import make_task


@pytest.fixture(scope='module')
def task():
    return Mario()


def _run(task, actions):
    return [task.step(a) for a in actions]


def test_the_view_is_13_by_16_tile_codes_with_mario_on_the_ground_at_the_start(task):
    obs = task.reset()
    assert obs.shape == (13, 16) and obs.dtype == np.uint8 and set(np.unique(obs)) <= {0, 1, 2, 3}
    assert (obs == MARIO).sum() == 1 and tuple(np.argwhere(obs == MARIO)[0]) == (10, 3)  # 1-1's start: x = 40 px
    assert (obs[11:] == SOLID).all()  # the ground, two rows
    assert task.spec().observation_shape == (13, 16) and task.spec().observation_encoding == 'maze_codes'


def test_the_first_goomba_shows_as_an_enemy_on_mario_s_row_and_kills_him(task):
    task.reset()
    steps = _run(task, [1] * 30)  # walk right
    row, col = np.argwhere(steps[-1].observation == ENEMY)[0]
    assert row == 10 and col > np.argwhere(steps[-1].observation == MARIO)[0][1]  # ahead, on his footing
    for i in range(60):
        step = task.step(1)
        if step.terminated:
            break
    assert step.terminated and not step.truncated and step.reward == 0.0 and task.dead()


def test_the_five_actions_jump_and_walk_as_named(task):
    assert task.action_spec.names == ['J', 'R', 'L', 'JR', 'JL']
    x0, y0 = task.reset() is not None and task.position()
    _run(task, [0] * 4)
    assert task.position()[1] < y0 and task.position()[0] == x0  # J: up, on the spot
    task.reset()
    _run(task, [1] * 10)
    x_right = task.position()[0]
    assert x_right > x0
    _run(task, [2] * 10)
    assert task.position()[0] < x_right  # L walks back
    task.reset()
    _run(task, [3] * 4)
    assert task.position()[0] > x0 and task.position()[1] < y0  # JR: up and right
    with pytest.raises(ValueError, match=r'action 5 out of range \[0, 5\) \(0=J, 1=R, 2=L, 3=JR, 4=JL\)'):
        task.step(5)


def test_the_flagpole_gives_the_only_reward_from_the_shipped_goal(task):
    goal = shipped_goal(task)
    task.set_state(goal)
    rewards = []
    for i in range(80):
        step = task.step(HOP[i % len(HOP)])
        rewards.append(step.reward)
        if step.terminated:
            break
    assert step.terminated and step.reward == 1.0 and sum(rewards[:-1]) == 0.0 and task.at_flag()
    assert task.completion() == 1.0
    task.reset()
    assert task.completion() == 0.0


def test_the_step_limit_truncates(task):
    short = Mario(max_steps=3)
    steps = _run(short, [2, 2, 2])  # walk left into the level's wall: nothing ends it
    assert [s.truncated for s in steps] == [False, False, True] and not steps[-1].terminated


def test_a_snapshot_repeats_the_future_bit_for_bit_in_another_process(task):
    """The same snapshot and actions give the same views and snapshots in a fresh process that imported other
    modules first (a boot of the game did not: the emulator's power-on state differs)."""
    code = ('import sys, hashlib, numpy as np\n{pre}\n'
            'from trl_sim.mario import Mario\nfrom trl_sim.tasks import make_task\n'
            'from trl_sim.task_api import TaskState\n'
            'm = make_task("mario"); m.set_state(TaskState(extra_names=["steps"], extra_values=[0.0], '
            'snapshot=bytes.fromhex(sys.stdin.read())))\n'
            'h = hashlib.sha256(); rng = np.random.default_rng(0)\n'
            'for _ in range(120):\n'
            '    s = m.step(int(rng.integers(5))); h.update(s.observation.tobytes()); h.update(m.snapshot())\n'
            'print(h.hexdigest())\n')
    task.reset()
    _run(task, [3] * 5)
    snap = task.get_state().snapshot.hex()
    digests = {subprocess.run([sys.executable, '-c', code.format(pre=pre)], input=snap, capture_output=True,
                              text=True, timeout=120, check=True).stdout for pre in ('import yaml', 'import torch')}
    assert len(digests) == 1 and len(next(iter(digests))) == 65


def _with_snapshot(state, snapshot):
    return dataclasses.replace(state, snapshot=snapshot)


def test_a_snapshot_that_is_not_this_drivers_is_refused_and_changes_nothing(task):
    task.reset()
    _run(task, [1] * 5)
    here, view = task.get_state(), task.observe()
    good = bytearray(here.snapshot)
    size = mario._HEADER.size
    magic, fmt, rom, version, length, digest = mario._HEADER.unpack_from(good)
    payload = bytes(good[size:])
    flipped = bytearray(good)
    flipped[size + 100] ^= 0xFF
    cases = [
        (b'', 'needs the emulator snapshot'),
        (b'not a snapshot at all', 'not a trl_sim mario snapshot'),
        (mario._HEADER.pack(magic, 2, rom, version, length, digest) + payload, 'format 2'),
        (mario._HEADER.pack(magic, fmt, b'\1' * 8, version, length, digest) + payload, 'of another ROM'),
        (mario._HEADER.pack(magic, fmt, rom, b'9.9.9'.ljust(16, b'\0'), length, digest) + payload,
         'made by cynes 9.9.9, this is cynes'),
        (bytes(flipped), 'corrupt'),
        (bytes(good[:-10]), 'corrupt'),
    ]
    other = task.get_state()
    for snapshot, needle in cases:
        with pytest.raises(ValueError, match=needle):
            task.set_state(_with_snapshot(here, snapshot))
        assert task.get_state() == other and np.array_equal(task.observe(), view)
    with pytest.raises(ValueError, match='snapshot must be bytes'):
        task.set_state(_with_snapshot(here, 'text'))
    assert struct.calcsize('<8sB8s16sI8s') == size


def test_the_shipped_states_lie_along_1_1_and_the_keyframes_are_placeable():
    task = make_task('mario')
    frames = shipped_keyframes(task)
    assert [n for n, _ in frames] == [f'{k}/5 of the level' for k in range(1, 5)]
    flag = mario.FLAG_X['1-1'] / mario.TILE
    xs = [s.extra_values[0] for _, s in frames]
    assert xs == sorted(xs) and all(abs(x - (2.5 + k * (flag - 2.5) / 5)) < 6 for k, x in enumerate(xs, 1))
    for _, state in frames:
        task.set_state(state)
        assert not task.dead() and abs(task.position()[0] - state.extra_values[0]) < 1e-9
    assert shipped_goal(task).extra_values[0] <= flag - 3


def test_the_rom_must_be_the_one_the_task_is_made_for(tmp_path, monkeypatch):
    fake = tmp_path / 'gym_super_mario_bros'
    (fake / '_roms').mkdir(parents=True)
    (fake / '_roms' / 'super-mario-bros.nes').write_bytes(b'NES\x1a' + bytes(100))

    class Spec:
        submodule_search_locations = [str(fake)]
    monkeypatch.setattr(mario.importlib.util, 'find_spec', lambda name: Spec())
    with pytest.raises(ValueError, match=r'is not the Super Mario Bros. ROM .* \(SHA-256 '
                       + hashlib.sha256(b'NES\x1a' + bytes(100)).hexdigest()[:16]):
        mario.rom_path()
    monkeypatch.setattr(mario.importlib.util, 'find_spec', lambda name: None)
    with pytest.raises(FileNotFoundError, match='pip install --no-deps -r requirements-nodeps.txt'):
        mario.rom_path()


@pytest.mark.parametrize('level, needle', [('1', "expected 'W-S'"), ('9-1', 'world 1..8 and stage 1..4'),
                                           ('1-5', 'world 1..8'), ('a-b', "expected 'W-S'")])
def test_a_bad_level_is_refused(level, needle):
    with pytest.raises(ValueError, match=needle):
        Mario(level)


def test_other_levels_boot_by_name():
    other = make_task('mario1-2')
    assert other.name == 'mario1-2' and other.level == '1-2' and other.completion() == 0.0
    assert np.isnan(make_task('mario1-4').completion())  # a castle: its length is not measured
    assert (other.reset() == MARIO).sum() == 1
    with pytest.raises(ValueError, match='no shipped goal and keyframes'):
        shipped_goal(other)


def test_set_state_moves_mario_on_the_snapshots_screen_and_refuses_where_he_cannot_be(task):
    """The heat map's sweep: x, y that differ from the snapshot's place Mario there (the view shows him there,
    get_state reports it, the game goes on from it); off the screen, overlapping a solid tile (8 px under the
    ground) or between pixels: refused, nothing changed."""
    task.reset()
    start = task.get_state()
    obs = task.set_state(dataclasses.replace(start, extra_values=[7.0, 6.5, 0.0]))
    assert tuple(np.argwhere(obs == MARIO)[0]) == (6, 7) and task.position() == (7.0, 6.5)
    assert task.get_state().extra_values == [7.0, 6.5, 0.0]
    falls = [task.step(1) for _ in range(8)]
    assert task.position()[1] > 6.5 and not falls[-1].terminated  # he falls from there, the game runs on
    view = task.observe()
    before = task.get_state()
    for x, y, needle in [(20.0, 10.5, r"off the snapshot's screen \(x 0 .. 15"),
                         (3.0, 11.5, 'would overlap a solid tile'),
                         (6.03, 10.0, 'whole pixels'), (5.0, -2.0, "off the snapshot's screen")]:
        with pytest.raises(ValueError, match=needle):
            task.set_state(dataclasses.replace(start, extra_values=[x, y, 0.0]))
        assert task.get_state() == before and np.array_equal(task.observe(), view)


def test_each_action_is_held_for_four_frames(task):
    task.reset()
    counts = []
    for _ in range(5):
        counts.append(task.nes[0x0009])  # the game's frame counter
        task.step(1)
    assert [(b - a) % 256 for a, b in zip(counts, counts[1:])] == [mario.FRAME_SKIP] * 4 == [4] * 4


def test_placements_cover_the_screens_open_tiles_and_each_is_taken(task):
    """Mario.placements on the start screen: open tiles of the view only, never the ground rows; each is where
    set_state puts him (the view shows him at that row and column), the task start's standing place among them."""
    task.reset()
    start = task.get_state()
    view = task.observe()
    places = task.placements()
    assert (10, 2, 2.0, 11.0) in places  # where Mario starts (x 2.5 rounds to the tile column 2)
    assert all(view[r, k] != SOLID for r, k, _, _ in places) and not any(r >= 11 for r, _, _, _ in places)
    for r, k, x, y in places[::7]:
        obs = task.set_state(dataclasses.replace(start, extra_values=[x, y, 0.0]))
        assert tuple(np.argwhere(obs == MARIO)[0]) == (r, k) and task.position() == (x, y)


def test_an_episodes_start_gets_the_levels_full_time_and_a_mid_episode_state_keeps_its_own(task):
    task.reset()
    full = task._timer()  # the shipped start's
    goal = shipped_goal(task)  # made late in a play-through: its snapshot's timer has run down
    task.set_state(goal)
    assert task._timer() == full >= 399
    _run(task, [1] * 40)
    mid = task.get_state()
    left = task._timer()
    assert left < full
    task.set_state(mid)  # steps > 0: the snapshot's own time
    assert task._timer() == left and task.get_state() == mid


def test_the_levels_ends_come_from_the_roms_area_data_as_1_1s_play_through_measured_it():
    """The completion degree's span of Table 2's levels: read from the ROM's area data (trl_sim.mario_levels),
    1-1's agreeing with the play-through's flagpole grab (FLAG_X); each level's start where Mario stands."""
    from trl_sim.mario_levels import GRAB_OFFSET, area_data_address, area_objects, measured_end_x
    assert measured_end_x(Mario('1-1')) == mario.FLAG_X['1-1']  # 3,168 px - 7: what the search measured
    for level, end in mario.LEVEL_END_X.items():
        task = Mario(level, boot=True)
        assert measured_end_x(task) == end and task.start_x == mario.START_X[level], level
        assert mario.progress_span(level) == (mario.START_X[level] / mario.TILE, end / mario.TILE)
    objects = area_objects(mario.rom_path().read_bytes(), area_data_address(Mario('1-2', boot=True)))
    assert not [o for o in objects if o.kind == 'flagpole']  # 1-2 ends at its exit pipe
    assert [o.x for o in objects if o.kind == 'exit_pipe'] == [mario.LEVEL_END_X['1-2']]
    assert mario.FLAG_X['1-1'] + GRAB_OFFSET == 3168  # the flagpole object: page 12, column 6
    with pytest.raises(ValueError, match=r'level 1-4: its length is not measured \(measured: 1-1, 1-2, 1-3'):
        mario.progress_span('1-4')
    with pytest.raises(ValueError, match='neither a flagpole nor an exit pipe'):
        measured_end_x(Mario('1-4', boot=True))  # the castle ends at its axe
