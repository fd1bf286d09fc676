"""The curriculum loop's classifier, when it is the tendency node (variant trl): the workers submit episodes to it
directly, the loop asks for the update after each phase through the TrainTendency action, waited for as long as
the tendency node is up (an update may take minutes)."""
import time

from trl_common.ros.service_link import ServiceLink
from trl_learning.curriculum_service import CurriculumService


class RemoteTendency:
    held_observations = 0

    def __init__(self, link: ServiceLink, prefix: str, service: CurriculumService, logger):
        from trl_msgs.action import TrainTendency
        self.link, self.name, self.action = link, f'{prefix}/train', TrainTendency
        self.service, self.log = service, logger

    def add_episode(self, observations, success):  # never called: PhaseTraining.episodes is empty here
        raise RuntimeError('curriculum_node: episodes go to the tendency node directly')

    def hints(self, observations):
        raise RuntimeError('curriculum_node: hints are fetched by the policy workers')

    def update(self):
        phase = self.service.status().phase_index
        started = time.monotonic()

        def feedback(msg):
            f = msg.feedback
            if f.epoch == f.epochs or f.epoch % 5 == 0:
                self.log.info(f'tendency update of phase {phase}: epoch {f.epoch}/{f.epochs}, loss {f.loss:.3f}')

        r = self.link.run_action(self.action, self.name, self.action.Goal(phase_index=phase), feedback,
                                 should_stop=lambda: self.service.closed)
        if r.success:
            self.log.info(f'tendency trained on phase {phase}: {r.samples} of {r.held} observations, loss '
                          f'{r.loss:.3f}, accuracy {r.accuracy:.2f}, {time.monotonic() - started:.1f} s')
        else:
            self.log.warning(f'tendency update of phase {phase} refused: {r.message}')
