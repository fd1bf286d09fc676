"""tendency_node as its own process, driven by the project's own client (trl_learning.ros.workers.WorkerLink): hints
before and after training, the TrainTendency action (feedback, cancel, a repeated goal trains once, hints served while
it trains), the phase rules (it follows the curriculum's phase_status), the model saved and reloaded, the
rollback when a resumed curriculum redoes a phase, and malformed requests answered while the node stays up."""
import contextlib
import subprocess
import threading
import time

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trl_msgs.action import TrainTendency
from trl_msgs.msg import LabelledEpisode, Observation, PhaseStatus
from trl_msgs.srv import EvaluateTendency, SubmitEpisodes

from helpers.ros_proc import REPO, start_process, stop_process
from trl_learning.ros.workers import Endpoints, WorkerLink
from trl_common.ros.convert import image_msg

pytestmark = pytest.mark.ros
NODE = str(REPO / 'ros2_ws/install/trl_learning/lib/trl_learning/tendency_node')
# no driver in these tests: the node is told what its observations are (a 9 x 9 Maze view)
STANDALONE = ['-p', "task_spec:=''", '-p', 'obs_shape:=[9, 9]', '-p', 'encoding:=mono8']


def _obs(value, size=9, encoding='mono8'):
    return Observation(image=image_msg(np.full((size, size), value, dtype=np.uint8), encoding))


def _episode(value, success, phase=1, n=12):
    return LabelledEpisode(phase_index=phase, success=success, observations=[_obs(value)] * n)


class Tendency:
    """The node's services and action, and a fake curriculum publishing its phase."""

    def __init__(self, ns):
        self.ns = ns
        self.link = WorkerLink(0, Endpoints(timeout_s=30.0, retry_after_s=2.0), node_name=f'{ns}_client')
        qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
        self.status_pub = self.link.node.create_publisher(PhaseStatus, f'/{ns}/curriculum/phase_status', qos)

    def phase(self, index, state='training'):
        self.status_pub.publish(PhaseStatus(phase_index=index, state=state))
        # the node takes the status in its own time: wait until a probe submit of a far phase names it
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            r = self.submit(_episode(0, False, phase=10 ** 6, n=1))
            if f'in phase {index} ({state})' in r.message:
                return
            self.link.executor.spin_once(timeout_sec=0.05)
        raise AssertionError(f'the node never saw phase {index}: {r.message}')

    def evaluate(self, *observations):
        return self.link.call(EvaluateTendency, f'/{self.ns}/tendency_node/evaluate',
                              EvaluateTendency.Request(observations=list(observations)))

    def submit(self, *episodes):
        return self.link.call(SubmitEpisodes, f'/{self.ns}/tendency_node/submit',
                              SubmitEpisodes.Request(episodes=list(episodes)))

    def train(self, phase, on_feedback=None):
        return self.link.run_action(TrainTendency, f'/{self.ns}/tendency_node/train',
                                    TrainTendency.Goal(phase_index=phase), on_feedback)

    def close(self):
        self.link.close()


def _start(tmp_path, ns, *params):
    return start_process([NODE, '--ros-args', *STANDALONE, '-p', f'run_dir:={tmp_path / "run"}',
                          '-p', 'epochs:=40', '-p', f'curriculum:=/{ns}/curriculum', *params,
                          '-r', f'__ns:=/{ns}'], tmp_path / f'{ns}.log')


def test_hints_training_phases_persistence_and_bad_input(tmp_path):
    proc = _start(tmp_path, 'tn', '-p', 'max_request_observations:=100')
    t = Tendency('tn')
    try:
        before = t.evaluate(_obs(3), _obs(0))
        assert before.success and list(before.hints) == [0.0, 0.0]  # untrained: no hint
        assert 'no phase status from the curriculum' in t.submit(_episode(3, True)).message
        t.phase(1)
        bad = [
            (t.evaluate(_obs(1, size=8)), 'shape (8, 8)'),
            (t.evaluate(Observation(image=image_msg(np.zeros((9, 9, 3), np.uint8), 'rgb8'))), "encoding 'rgb8'"),
            (t.evaluate(), 'no observations'),
            (t.evaluate(*[_obs(1)] * 101), 'at most 100'),
            (t.submit(), 'no episodes'),
            (t.submit(_episode(3, True, n=101)), 'at most 100'),
            (t.submit(_episode(3, True), _episode(1, False, phase=2)), 'one phase at a time'),
            (t.submit(_episode(3, True, phase=2)), 'the curriculum is in phase 1'),    # not yet
            (t.submit(_episode(3, True, phase=0)), '1-based'),
            (t.train(0), '1-based'),
            (t.train(2), 'the curriculum is in phase 1'),
            (t.train(1), 'nothing to train on for phase 1'),
        ]
        for response, needle in bad:
            assert not response.success and needle in response.message, (needle, response.message)
            assert len(response.message) <= 300
        broken = _episode(3, True)
        broken.observations[5] = _obs(3, size=7)
        refused = t.submit(_episode(3, True), broken)
        assert not refused.success and 'observation 5' in refused.message

        stored = t.submit(_episode(3, True), _episode(1, False))
        assert stored.success and stored.stored_observations == 24  # the refused batches stored nothing
        epochs = []
        trained = t.train(1, lambda msg: epochs.append(msg.feedback.epoch))
        assert trained.success and trained.samples == 24 and trained.held == 24 and trained.accuracy == 1.0
        t.link.executor.spin_once(timeout_sec=0.1)
        assert epochs and epochs[-1] == 40 and epochs == sorted(epochs)  # feedback after every epoch
        again = t.train(1)  # a goal sent again (its answer lost): the same update, not a second one
        assert again.success and (again.loss, again.samples) == (trained.loss, trained.samples)
        after_1 = t.evaluate(_obs(3), _obs(1))
        assert after_1.hints[0] > 0 > after_1.hints[1]
        assert after_1.probabilities[0] > 0.5 > after_1.probabilities[1]

        t.phase(1, 'extending')  # building phase 2: its episodes are taken, phase 1's are stale
        assert 'stale' in t.submit(_episode(3, True, phase=1)).message
        assert 'the curriculum is in phase 1' in t.submit(_episode(3, True, phase=3)).message
        assert t.submit(_episode(3, True, phase=2)).stored_observations == 12  # phase 1's data was dropped
        t.phase(2)
        assert t.submit(_episode(1, False, phase=2)).stored_observations == 24
        assert t.train(2).success
        after_2 = t.evaluate(_obs(3), _obs(1))
        assert proc.poll() is None
    finally:
        t.close()
        assert stop_process(proc) == 0, (tmp_path / 'tn.log').read_text()
    assert (tmp_path / 'run' / 'tendency.pt').is_file()

    # a restarted node loads the model; a curriculum that resumed before phase 2 (killed between the tendency's
    # save and its own) makes it roll back to the weights after phase 1
    restarted = _start(tmp_path, 'tn2')
    t = Tendency('tn2')
    try:
        assert list(t.evaluate(_obs(3), _obs(1)).hints) == list(after_2.hints)  # the saved model
        t.phase(2, 'extending')
        assert 'stale' in t.submit(_episode(3, True, phase=2)).message  # phase 2 is trained: survives a restart
        t.phase(2, 'training')
        assert list(t.evaluate(_obs(3), _obs(1)).hints) == list(after_1.hints)  # rolled back
        assert t.submit(_episode(3, True, phase=2)).success  # phase 2 is redone
    finally:
        t.close()
        assert stop_process(restarted) == 0, (tmp_path / 'tn2.log').read_text()
    assert 'rolled the model back' in (tmp_path / 'tn2.log').read_text()


def test_hints_are_served_while_an_update_trains_and_an_update_can_be_cancelled(tmp_path):
    proc = _start(tmp_path, 'tc', '-p', 'epochs:=100000')
    t = Tendency('tc')
    hinter = None
    try:
        t.phase(1)
        assert t.submit(_episode(3, True, n=64), _episode(1, False, n=64)).success
        seen, answered = [], []

        def hint_while_training():
            link = WorkerLink(1, Endpoints(timeout_s=30.0), node_name='tc_hinter')
            try:
                while not seen:
                    time.sleep(0.02)
                r = link.call(EvaluateTendency, '/tc/tendency_node/evaluate',
                              EvaluateTendency.Request(observations=[_obs(3)]))
                answered.append((r.success, len(seen)))
            finally:
                link.close()

        hinter = threading.Thread(target=hint_while_training, daemon=True)
        hinter.start()

        from rclpy.action import ActionClient
        client = ActionClient(t.link.node, TrainTendency, '/tc/tendency_node/train')
        assert client.wait_for_server(timeout_sec=30)
        sent = client.send_goal_async(TrainTendency.Goal(phase_index=1),
                                      feedback_callback=lambda m: seen.append(m.feedback.epoch))
        deadline = time.monotonic() + 60
        while not sent.done():
            assert time.monotonic() < deadline
            t.link.executor.spin_once(timeout_sec=0.05)
        handle = sent.result()
        while not answered:
            assert time.monotonic() < deadline, 'no hint was answered while the update ran'
            t.link.executor.spin_once(timeout_sec=0.05)
        assert answered[0][0] and answered[0][1] < 100000  # answered mid-update
        cancelling = handle.cancel_goal_async()
        result = handle.get_result_async()
        while not result.done():
            assert time.monotonic() < deadline, 'the cancelled update never ended'
            t.link.executor.spin_once(timeout_sec=0.05)
        assert not result.result().result.success and 'cancelled' in result.result().result.message
        assert cancelling.done()
        # the phase is not trained and its data is still held
        assert t.submit(_episode(3, True, n=1)).stored_observations == 129
    finally:
        t.close()
        if hinter is not None:
            hinter.join(timeout=30)
        assert stop_process(proc) == 0, (tmp_path / 'tc.log').read_text()


# the one-line exit 2 of a started node (the other refusals: trl_learning/test/test_node_configs.py)
@pytest.mark.parametrize('params,needle', [(['-p', 'encoding:=jpeg'], "encoding = 'jpeg'"),
                                           (['-p', 'epochs:=0'], 'epochs = 0')])
def test_invalid_parameter_exits_at_once_naming_it(params, needle):
    out = subprocess.run([NODE, '--ros-args', *params], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and needle in out.stderr


def test_a_corrupt_saved_model_is_named(tmp_path):
    run = tmp_path / 'run'
    run.mkdir()
    (run / 'tendency.pt').write_bytes(b'garbage')
    out = subprocess.run([NODE, '--ros-args', '-p', f'run_dir:={run}', *STANDALONE], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2 and 'tendency.pt: cannot load the tendency model' in out.stderr


def test_the_workers_own_hints_from_the_weights_topic_equal_evaluates(tmp_path):
    """hint_source 'weights': a worker's hints computed from the node's latched ~/weights (TopicHints, the policy
    workers' default) are ~/evaluate's for the same observations, before the first update (all 0) and after
    one, and after the node restarted from its tendency.pt (published at start)."""
    from trl_learning.ros import workers
    endpoints = Endpoints(tendency='/tw/tendency_node', timeout_s=30.0, retry_after_s=2.0)
    frames = [np.full((9, 9), v, dtype=np.uint8) for v in (0, 1, 2, 3, 4, 2)]

    def both(t, hints):
        served = t.evaluate(*[Observation(image=image_msg(f, 'mono8')) for f in frames])
        assert served.success, served.message
        deadline = time.monotonic() + 20  # the topic's newest weights reach the worker while its calls spin
        while True:
            mine = hints(np.stack(frames))
            if np.allclose(mine, served.hints, atol=1e-6) or time.monotonic() > deadline:
                return mine, np.asarray(served.hints)
            time.sleep(0.05)

    with _node_as_a_workers_peer(tmp_path) as t:
        hints = workers.TopicHints(endpoints)
        mine, served = both(t, hints)
        assert np.array_equal(mine, np.zeros(6)) and np.array_equal(served, np.zeros(6))
        t.phase(1)
        assert t.submit(_episode(4, True), _episode(1, False)).success
        assert t.train(1).success
        mine, served = both(t, hints)
        assert not np.allclose(served, 0.0)
        np.testing.assert_allclose(mine, served, atol=1e-6)
    with _node_as_a_workers_peer(tmp_path) as t:  # restarted: the model from tendency.pt, published at start
        mine, again = both(t, workers.TopicHints(endpoints))
        np.testing.assert_allclose(again, served, atol=1e-6)
        np.testing.assert_allclose(mine, again, atol=1e-6)


@contextlib.contextmanager
def _node_as_a_workers_peer(tmp_path):
    """A tendency node in namespace /tw, and a client whose link is this process's worker link (TopicHints
    subscribes on it)."""
    from trl_learning.ros import workers
    proc = _start(tmp_path, 'tw')
    t = Tendency('tw')
    workers._LINK = t.link
    try:
        yield t
    finally:
        workers._LINK = None
        workers._TOPIC_HINTS.clear()
        t.close()
        assert stop_process(proc) == 0
