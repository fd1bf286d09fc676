"""a3c.device: auto | cpu | cuda[:N]. Where no GPU is (this machine), 'auto' is the CPU and 'cuda' is refused
naming the parameter; a worker's network, LSTM states and gradients then stay on the CPU. (The CUDA path,
weights pulled to the GPU and gradients handed back to the shared CPU model, has not run here: no GPU.)"""
import pytest
import torch

from trl_learning.a3c import A3CConfig, BatchedWorker, SharedAdam, Worker, resolve_device
from trl_learning.networks import build_network
from trl_sim.maze import Maze


def test_auto_is_cuda_where_torch_sees_a_gpu_and_the_cpu_elsewhere():
    assert resolve_device('auto').type == ('cuda' if torch.cuda.is_available() else 'cpu')
    assert resolve_device('cpu') == torch.device('cpu')


@pytest.mark.skipif(torch.cuda.is_available(), reason='this machine has a GPU')
@pytest.mark.parametrize('name', ['cuda', 'cuda:0'])
def test_a_gpu_that_is_not_there_is_refused_naming_the_parameter(name):
    with pytest.raises(ValueError, match=f"A3CConfig.device = '{name}': torch sees no CUDA device"):
        A3CConfig(device=name).validate()


@pytest.mark.parametrize('name', ['gpu', 'cuda:x', ''])
def test_an_unknown_device_is_refused(name):
    with pytest.raises(ValueError, match="must be 'auto', 'cpu', 'cuda' or 'cuda:N'"):
        A3CConfig(device=name).validate()


@pytest.mark.parametrize('lanes', [1, 2])
def test_a_worker_acts_and_updates_on_its_device(lanes):
    config = A3CConfig(workers=1, t_max=4, device='auto')
    shared = build_network('maze', (5, 9, 9), 4)
    optimizer = SharedAdam(shared.parameters(), lr=1e-3)
    ws = [Worker(k, config, shared, optimizer, Maze(7, layout_seed=3)) for k in range(lanes)]
    worker = ws[0] if lanes == 1 else BatchedWorker(ws)
    before = [p.detach().clone() for p in shared.parameters()]
    worker.run_update()
    assert ws[0].device == resolve_device('auto') and ws[0].lstm_state[0].device.type == ws[0].device.type
    assert all(p.device.type == 'cpu' for p in shared.parameters())  # the shared model stays in CPU memory
    assert any(not torch.equal(a, b) for a, b in zip(before, shared.parameters()))  # the update reached it
    assert all(bool(torch.isfinite(p).all()) for p in shared.parameters())
