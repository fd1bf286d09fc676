"""Crash-safe A3C checkpoints: model, optimizer state, counters and RNG states.

Written atomically (a temporary file in the same folder, fsync, then rename over the target), so a crash or a
full disk mid-save leaves the previous checkpoint whole. A full disk (or quota) raises NoSpaceError, whose message
is the one line "No space left on device writing <file>". Loaded with torch.load(weights_only=True): a checkpoint
is data, never code. Every failure names the file and what is wrong with it.
"""
import errno
import os
import pathlib
import random
from typing import Optional

import numpy as np
import torch

FORMAT = 'trl-a3c-checkpoint/1'
NO_SPACE = (errno.ENOSPC, errno.EDQUOT)


class NoSpaceError(OSError):
    """A run file could not be written for lack of space; str() is "No space left on device writing <file>"."""

    def __str__(self) -> str:
        return str(self.strerror)


def no_space_error(exc: BaseException, path) -> Optional[NoSpaceError]:
    """A NoSpaceError naming `path` if `exc`, or an exception it came from, is ENOSPC or EDQUOT (torch.save turns
    the OSError of a failed write into a RuntimeError); else None."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, NoSpaceError):
            return exc
        if isinstance(exc, OSError) and exc.errno in NO_SPACE:
            return NoSpaceError(exc.errno, f'No space left on device writing {path}', str(path))
        exc = exc.__cause__ or exc.__context__
    return None


def _atomic_write(path, write) -> pathlib.Path:
    """write(file) to a temporary file in the same folder, fsync, rename over `path`: readers see the old file or
    the new one, never half of one, and a failed write leaves the old file as it was and removes the temporary
    one. No space left: NoSpaceError naming `path`."""
    path = pathlib.Path(path)
    tmp = path.with_name(f'.{path.name}.tmp-{os.getpid()}')
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, 'wb') as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except Exception as exc:
        full = no_space_error(exc, path)
        if full is None:
            raise
        raise full from exc
    finally:
        try:
            tmp.unlink()
        except FileNotFoundError:
            pass
    return path


def atomic_torch_save(payload, path) -> None:
    """torch.save, crash-safe (see _atomic_write)."""
    _atomic_write(path, lambda f: torch.save(payload, f))


def _network_entry(a3c) -> dict:
    """What a checkpoint says of its network; `curiosity` only when it carries ICM (so older checkpoints, which
    never do, still match a learner without it)."""
    model = a3c.model
    entry = {'preset': a3c.config.network, 'input_shape': list(model.input_shape), 'num_actions': model.num_actions}
    if getattr(model, 'icm', None) is not None:
        entry['curiosity'] = True
    if a3c.config.lstm_layer_norm:  # only when set: older checkpoints still match a plain LSTM
        entry['lstm_layer_norm'] = True
    return entry


def _described(net: dict) -> str:
    return (f'{net["preset"]}{" with ICM (a3c.curiosity)" if net.get("curiosity") else " without ICM"}'
            f'{", its LSTM layer-normalised (a3c.lstm_layer_norm)" if net.get("lstm_layer_norm") else ""} with input '
            f'shape {net["input_shape"]} and {net["num_actions"]} actions')


def save_checkpoint(path, a3c, extra: dict = None) -> pathlib.Path:
    path = pathlib.Path(path)
    model = a3c.model
    payload = {
        'format': FORMAT,
        'network': _network_entry(a3c),
        'model': model.state_dict(),
        'optimizer': a3c.optimizer.state_dict(),
        'counters': {'global_steps': int(a3c.global_steps), 'episodes': int(a3c.episodes)},
        'rng': {'torch': torch.get_rng_state(), 'python': list(random.getstate()[1]),
                'python_version': random.getstate()[0], 'python_gauss': random.getstate()[2],
                'numpy': np.random.get_state()[1].tolist(), 'numpy_pos': int(np.random.get_state()[2])},
        'extra': extra or {},
    }
    atomic_torch_save(payload, path)
    return path


def load_checkpoint(path, a3c, restore_rng: bool = True) -> dict:
    """Load into an A3C whose network matches; returns the checkpoint's `extra` dict."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f'{path}: no such checkpoint')
    try:
        payload = torch.load(path, weights_only=True)
    except Exception as exc:
        raise ValueError(f'{path}: not a readable checkpoint (corrupt or truncated?): {type(exc).__name__}: '
                         f'{str(exc).splitlines()[0] if str(exc) else ""}') from exc
    if not isinstance(payload, dict) or payload.get('format') != FORMAT:
        raise ValueError(f'{path}: not a {FORMAT} file')
    net = payload['network']
    model = a3c.model
    mine = _network_entry(a3c)
    if net != mine:
        raise ValueError(f'{path}: checkpoint of network {_described(net)}; this learner is {_described(mine)}')
    try:
        model.load_state_dict(payload['model'])
        a3c.optimizer.load_state_dict(payload['optimizer'])
    except (RuntimeError, KeyError, ValueError) as exc:
        raise ValueError(f'{path}: weights do not fit this network: {str(exc).splitlines()[0]}') from exc
    a3c.optimizer.share_memory()  # load_state_dict replaces the state tensors: share the new ones
    a3c.global_steps = payload['counters']['global_steps']
    a3c.episodes = payload['counters']['episodes']
    if restore_rng:
        rng = payload['rng']
        torch.set_rng_state(rng['torch'])
        random.setstate((rng['python_version'], tuple(rng['python']), rng['python_gauss']))
        np.random.set_state(('MT19937', np.array(rng['numpy'], dtype=np.uint32), rng['numpy_pos']))
    return payload['extra']


def atomic_json_save(payload, path) -> pathlib.Path:
    """JSON, crash-safe (see _atomic_write)."""
    import json
    text = json.dumps(payload, indent=2, sort_keys=True) + '\n'
    return _atomic_write(path, lambda f: f.write(text.encode()))


def atomic_text_save(text: str, path) -> pathlib.Path:
    """A text file (UTF-8), crash-safe (see _atomic_write)."""
    return _atomic_write(path, lambda f: f.write(text.encode()))


def drop_torn_last_line(path) -> None:
    """A CSV a crash cut mid-row (no final newline): the torn row is cut off, so the next append starts a new
    line instead of gluing onto it (metrics.csv, task_start_eval.csv)."""
    data = pathlib.Path(path).read_bytes()
    if data and not data.endswith(b'\n'):
        with open(path, 'r+b') as f:
            f.truncate(data.rfind(b'\n') + 1)
