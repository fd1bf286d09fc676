"""A full disk says so: every run file that cannot be written is named ("No space left on device writing <file>"),
the launcher exits 1, and what was written before (checkpoints, params) stays whole. In-process with a write that
fails with ENOSPC (runs everywhere), and for real on a 1 MiB tmpfs (root only, where mount works)."""
import errno
import os
import pathlib
import subprocess
import types

import pytest
import torch

from trl_learning import checkpoint
from trl_learning.checkpoint import NoSpaceError, atomic_json_save, atomic_torch_save
from trl_tools import launch_plan, train
from trl_tools.supervisor import Running


class _FullAfter:
    """A file whose writes fail with ENOSPC once `limit` bytes are written (what a full disk does)."""

    def __init__(self, f, limit):
        self._f, self._left = f, limit

    def write(self, data):
        if len(data) > self._left:
            self._f.write(bytes(data[:self._left]))
            self._left = 0
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self._left -= len(data)
        return self._f.write(data)

    def __getattr__(self, name):
        return getattr(self._f, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._f.close()


def _disk_full_for(monkeypatch, names, limit=10):
    """The atomic writers' temporary files of `names` (file names) fail after `limit` bytes."""
    real_open = open

    def fake_open(path, mode='r', *args, **kwargs):
        f = real_open(path, mode, *args, **kwargs)
        if 'w' in mode and any(pathlib.Path(path).name.startswith(f'.{n}.tmp-') for n in names):
            return _FullAfter(f, limit)
        return f
    monkeypatch.setattr(checkpoint, 'open', fake_open, raising=False)


def _temp_files(folder):
    return [p.name for p in pathlib.Path(folder).rglob('*') if '.tmp' in p.name]


@pytest.mark.parametrize('limit', [0, 100, 5000])
def test_a_checkpoint_that_does_not_fit_names_the_file_and_leaves_the_old_one(tmp_path, monkeypatch, limit):
    path = tmp_path / 'policy.pt'
    atomic_torch_save({'w': torch.ones(3)}, path)
    old = path.read_bytes()
    _disk_full_for(monkeypatch, ['policy.pt'], limit)
    with pytest.raises(NoSpaceError) as info:
        atomic_torch_save({'w': torch.zeros(100_000)}, path)  # torch.save turns the OSError into a RuntimeError
    assert str(info.value) == f'No space left on device writing {path}'
    assert info.value.errno == errno.ENOSPC and isinstance(info.value, OSError)
    assert path.read_bytes() == old and torch.load(path, weights_only=True)['w'].sum() == 3
    assert _temp_files(tmp_path) == []


def test_a_json_file_that_does_not_fit_names_the_file(tmp_path, monkeypatch):
    path = tmp_path / 'curriculum.json'
    atomic_json_save({'a': 1}, path)
    _disk_full_for(monkeypatch, ['curriculum.json'])
    with pytest.raises(NoSpaceError, match=f'^No space left on device writing {path}$'):
        atomic_json_save({'a': 'x' * 1000}, path)
    assert path.read_text().strip() == '{\n  "a": 1\n}' and _temp_files(tmp_path) == []


def test_other_write_errors_stay_what_they_are(tmp_path, monkeypatch):
    def fail(f):
        raise OSError(errno.EIO, 'I/O error')
    with pytest.raises(OSError) as info:
        checkpoint._atomic_write(tmp_path / 'x', fail)
    assert not isinstance(info.value, NoSpaceError) and info.value.errno == errno.EIO
    assert _temp_files(tmp_path) == []


@pytest.mark.parametrize('name', ['params.yaml', 'launcher.yaml'])
def test_a_new_run_on_a_full_disk_names_the_file_and_exits_1(tmp_path, monkeypatch, capsys, name):
    _disk_full_for(monkeypatch, [name])
    assert train.train('maze7', runs_root=str(tmp_path), dry_run=True) == 1
    [run] = list(tmp_path.iterdir())
    assert capsys.readouterr().err.strip() == f'trl train: No space left on device writing {run / name}'
    assert _temp_files(tmp_path) == []


def test_the_goal_file_on_a_full_disk_names_the_file_and_exits_1(tmp_path, monkeypatch, capsys):
    real = pathlib.Path.write_text

    def write_text(self, *args, **kwargs):
        if self.name == 'goal.yaml.tmp':  # trl_common.state_files.save_states writes this, then renames it
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(self, *args, **kwargs)
    monkeypatch.setattr(pathlib.Path, 'write_text', write_text)
    assert train.train('maze7', runs_root=str(tmp_path), dry_run=True) == 1
    [run] = list(tmp_path.iterdir())
    assert capsys.readouterr().err.strip() == f'trl train: No space left on device writing {run / "goal.yaml"}'


def test_a_resume_on_a_full_disk_names_the_file_exits_1_and_leaves_the_checkpoints(tmp_path, monkeypatch, capsys):
    assert train.train('maze7', runs_root=str(tmp_path), dry_run=True) == 0
    [run] = list(tmp_path.iterdir())
    atomic_torch_save({'format': checkpoint.FORMAT}, run / 'policy.pt')
    before = {p.name: p.read_bytes() for p in run.iterdir()}
    capsys.readouterr()
    _disk_full_for(monkeypatch, [launch_plan.SESSION_PARAMS])
    assert train.train(None, resume=str(run)) == 1
    assert capsys.readouterr().err.strip() == \
        f'trl train: No space left on device writing {run.resolve() / launch_plan.SESSION_PARAMS}'
    assert {p.name: p.read_bytes() for p in run.iterdir()} == before


def _dead(tmp_path, returncode, log_text, name='policy_node'):
    log = tmp_path / f'{name}.log'
    log.write_text(log_text)
    return Running(launch_plan.NodeLaunch(name, 'trl_learning', name, '/trl'),
                   types.SimpleNamespace(returncode=returncode), log)


def test_a_node_that_ran_out_of_disk_is_reported_so(tmp_path):
    dead = _dead(tmp_path, 1, '[INFO] training\npolicy_node: NoSpaceError: No space left on device writing '
                              '/runs/x/policy.pt\n')
    assert train._node_ended(tmp_path, dead) == (f'trl train: No space left on device writing /runs/x/policy.pt '
                                                 f'(policy_node exited with code 1; log: {dead.log})')
    dead = _dead(tmp_path, 1, '[INFO] training\npolicy_node: OSError: [Errno 28] No space left on device\n')
    assert train._node_ended(tmp_path, dead).startswith(f'trl train: No space left on device writing {tmp_path}/')


def test_a_node_killed_by_a_signal_is_reported_as_such(tmp_path):
    dead = _dead(tmp_path, -9, '[INFO] [1.0] [trl.policy_node]: training: 2 workers\n')
    assert train._node_ended(tmp_path, dead) == f'trl train: policy_node killed by SIGKILL (log: {dead.log})'
    dead = _dead(tmp_path, -15, '', 'sim_worker0')
    assert train._node_ended(tmp_path, dead) == f'trl train: sim_worker0 killed by SIGTERM (log: {dead.log})'
    dead = _dead(tmp_path, 2, 'sim_node: parameter task = x: unknown\n')
    assert train._node_ended(tmp_path, dead) == (f'trl train: policy_node exited with code 2: sim_node: parameter '
                                                 f'task = x: unknown (log: {dead.log})')


# ---------------------------------------------------------------------------------------------- a real full disk
@pytest.fixture
def tiny_disk(tmp_path):
    """A 1 MiB tmpfs (root and a mount-capable container only; else skipped)."""
    if os.geteuid() != 0:
        pytest.skip('mounting a tmpfs needs root')
    disk = tmp_path / 'disk'
    disk.mkdir()
    done = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=1m', 'tmpfs', str(disk)], capture_output=True,
                          text=True)
    if done.returncode != 0:
        pytest.skip(f'mount not allowed here: {done.stderr.strip()}')
    try:
        yield disk
    finally:
        subprocess.run(['umount', str(disk)], check=False)


def _fill(disk: pathlib.Path, leave: int = 0) -> None:
    """Fill the disk up to `leave` bytes (a filler file written until ENOSPC, then cut back by `leave`)."""
    filler = disk / 'filler'
    with open(filler, 'wb', buffering=0) as f:
        try:
            while True:
                f.write(b'\0' * 4096)
        except OSError as exc:
            assert exc.errno == errno.ENOSPC
    if leave:
        os.truncate(filler, max(0, filler.stat().st_size - leave))


def test_on_a_real_full_disk_a_checkpoint_names_the_file_and_the_old_one_stays(tiny_disk):
    path = tiny_disk / 'policy.pt'
    atomic_torch_save({'w': torch.ones(1000)}, path)
    old = path.read_bytes()
    with pytest.raises(NoSpaceError, match=f'^No space left on device writing {path}$'):
        atomic_torch_save({'w': torch.zeros(1_000_000)}, path)  # 4 MB on a 1 MiB disk
    assert path.read_bytes() == old and _temp_files(tiny_disk) == []
    _fill(tiny_disk)
    with pytest.raises(NoSpaceError, match=f'^No space left on device writing {tiny_disk / "status.json"}$'):
        atomic_json_save({'x': 1}, tiny_disk / 'status.json')
    with pytest.raises(NoSpaceError):
        atomic_torch_save({'w': torch.ones(1000)}, path)
    assert path.read_bytes() == old and _temp_files(tiny_disk) == []


def test_on_a_real_full_disk_the_launcher_names_the_file_and_exits_1(tiny_disk, capsys):
    assert train.train('maze7', runs_root=str(tiny_disk), dry_run=True) == 0
    [run] = list(tiny_disk.iterdir())
    atomic_torch_save({'format': checkpoint.FORMAT, 'w': torch.ones(1000)}, run / 'policy.pt')
    before = {p.name: p.read_bytes() for p in run.iterdir()}
    capsys.readouterr()
    _fill(tiny_disk)
    assert train.train(None, resume=str(run)) == 1  # the session's params file does not fit
    assert capsys.readouterr().err.strip() == \
        f'trl train: No space left on device writing {run.resolve() / launch_plan.SESSION_PARAMS}'
    assert {p.name: p.read_bytes() for p in run.iterdir()} == before and _temp_files(tiny_disk) == []
    assert train.train('maze7', runs_root=str(tiny_disk / 'runs'), dry_run=True) == 1  # a new run
    err = capsys.readouterr().err.strip()
    assert err.startswith('trl train: No space left on device writing ') and err.endswith('.yaml'), err
