"""tendency_node as its own process: hints before and after training, data dropped after an update, the model
saved in the run folder and loaded by a restarted node, malformed requests answered while the node stays up."""
import subprocess

import numpy as np
import pytest
from trl_msgs.msg import LabelledEpisode, Observation
from trl_msgs.srv import EvaluateTendency, SubmitEpisodes, TrainTendency

from helpers.ros_proc import REPO, call_service, ros_client, start_process, stop_process
from trl_sim.ros_convert import image_msg

pytestmark = pytest.mark.ros
NODE = str(REPO / 'ros2_ws/install/trl_learning/lib/trl_learning/tendency_node')


def _obs(value, size=9, encoding='mono8'):
    return Observation(image=image_msg(np.full((size, size), value, dtype=np.uint8), encoding))


def _episode(value, success, phase=1, n=12):
    return LabelledEpisode(phase_index=phase, success=success, observations=[_obs(value)] * n)


class Client:
    def __init__(self, node, executor, ns):
        self.node, self.executor = node, executor
        self.clients = {name: node.create_client(srv, f'/{ns}/tendency_node/{name}')
                        for name, srv in (('evaluate', EvaluateTendency), ('submit', SubmitEpisodes),
                                          ('train', TrainTendency))}
        assert all(c.wait_for_service(timeout_sec=30) for c in self.clients.values())

    def __call__(self, name, request):
        return call_service(self.node, self.executor, self.clients[name], request)


def _start(tmp_path, ns, *params):
    return start_process([NODE, '--ros-args', '-p', 'obs_shape:=[9, 9]', '-p', f'run_dir:={tmp_path / "run"}',
                          '-p', 'epochs:=40', *params, '-r', f'__ns:=/{ns}'], tmp_path / f'{ns}.log')


def test_hints_training_persistence_and_bad_input(tmp_path):
    proc = _start(tmp_path, 'tn')
    try:
        with ros_client('tn_client') as (node, executor):
            call = Client(node, executor, 'tn')
            before = call('evaluate', EvaluateTendency.Request(observations=[_obs(3), _obs(0)]))
            assert before.success and list(before.hints) == [0.0, 0.0]  # untrained: no hint

            bad_requests = [
                ('evaluate', EvaluateTendency.Request(observations=[_obs(1, size=8)]), 'shape (8, 8)'),
                ('evaluate', EvaluateTendency.Request(observations=[Observation(image=image_msg(
                    np.zeros((9, 9, 3), np.uint8), 'rgb8'))]), "encoding 'rgb8'"),
                ('evaluate', EvaluateTendency.Request(), 'no observations'),
                ('train', TrainTendency.Request(phase_index=0), '1-based'),
                ('submit', SubmitEpisodes.Request(), 'no episodes'),
                ('submit', SubmitEpisodes.Request(episodes=[_episode(3, True), _episode(1, False, phase=2)]),
                 'one phase at a time'),
            ]
            for name, request, needle in bad_requests:
                response = call(name, request)
                assert not response.success and needle in response.message, (name, response.message)
            broken = _episode(3, True)
            broken.observations[5] = _obs(3, size=7)
            refused = call('submit', SubmitEpisodes.Request(episodes=[_episode(3, True), broken]))
            assert not refused.success and 'observation 5' in refused.message

            stored = call('submit', SubmitEpisodes.Request(episodes=[_episode(3, True), _episode(1, False)]))
            assert stored.success and stored.stored_observations == 24  # the refused batch stored nothing
            trained = call('train', TrainTendency.Request(phase_index=1))
            assert trained.success and trained.samples == 24 and trained.accuracy == 1.0
            after = call('evaluate', EvaluateTendency.Request(observations=[_obs(3), _obs(1)]))
            assert after.hints[0] > 0 > after.hints[1]
            assert after.probabilities[0] > 0.5 > after.probabilities[1]
            straggler = call('submit', SubmitEpisodes.Request(episodes=[_episode(3, True, phase=1)]))
            assert not straggler.success and 'stale' in straggler.message  # phase 1 is trained already
            again = call('submit', SubmitEpisodes.Request(episodes=[_episode(3, True, phase=2)]))
            assert again.stored_observations == 12  # phase 1's data was dropped
            assert call('train', TrainTendency.Request(phase_index=2)).success
            empty = call('train', TrainTendency.Request(phase_index=3))
            assert not empty.success and 'nothing to train on for phase 3' in empty.message
            late = call('submit', SubmitEpisodes.Request(episodes=[_episode(3, True, phase=3)]))
            assert not late.success and 'stale' in late.message  # an empty phase 3 still closes phase 3
            final = call('evaluate', EvaluateTendency.Request(observations=[_obs(3), _obs(1)]))
            assert proc.poll() is None
    finally:
        assert stop_process(proc) == 0, (tmp_path / 'tn.log').read_text()
    assert (tmp_path / 'run' / 'tendency.pt').is_file()

    restarted = _start(tmp_path, 'tn2')
    try:
        with ros_client('tn2_client') as (node, executor):
            call = Client(node, executor, 'tn2')
            reloaded = call('evaluate', EvaluateTendency.Request(observations=[_obs(3), _obs(1)]))
            assert list(reloaded.hints) == list(final.hints)  # the saved model, not a fresh one
            resubmit = call('submit', SubmitEpisodes.Request(episodes=[_episode(3, True, phase=3)]))
            assert 'stale' in resubmit.message  # the trained phase survives the restart too
    finally:
        assert stop_process(restarted) == 0


@pytest.mark.parametrize('params,needle', [(['-p', 'encoding:=jpeg'], "encoding = 'jpeg'"),
                                           (['-p', 'obs_shape:=[9]'], 'obs_shape = [9]'),
                                           (['-p', 'hint_mapping:=linear'], "hint_mapping = 'linear'"),
                                           (['-p', 'epochs:=0'], 'epochs = 0')])
def test_invalid_parameter_exits_at_once_naming_it(params, needle):
    out = subprocess.run([NODE, '--ros-args', *params], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and needle in out.stderr


def test_a_corrupt_saved_model_is_named(tmp_path):
    run = tmp_path / 'run'
    run.mkdir()
    (run / 'tendency.pt').write_bytes(b'garbage')
    out = subprocess.run([NODE, '--ros-args', '-p', f'run_dir:={run}'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and 'tendency.pt: cannot load the tendency model' in out.stderr
