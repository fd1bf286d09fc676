"""The curriculum's run from start to end (no rclpy): resume or start, Alg. 1-3 (trl_loop.run_curriculum), then
the final stage from the task start. curriculum_node runs it in a thread of its own, on an environment over its
driver; everything the run decides is here, the node only builds the environment and answers services."""
from trl_common.state_files import load_states
from trl_learning.curriculum_files import RunLog, resume_point
from trl_learning.curriculum_service import CurriculumClosed, CurriculumService
from trl_learning.driver_env import DriverCurriculumEnv
from trl_learning.trl_config import TRLConfig
from trl_learning.trl_loop import ResumePoint, run_curriculum


def open_env(driver, config):
    """The curriculum's environment over `driver` (a state driver: trl_learning.ros.state_driver) for a
    CurriculumNodeConfig: returns the driver's reset state (what goal and keyframes must look like), the
    environment with the goal from config.goal_file, and the keyframes of config.keyframes_file (None: none)."""
    template = driver.reset()
    [(_, goal)] = load_states(config.goal_file, template, 'goal')[:1]
    env = DriverCurriculumEnv(driver, goal, config.episode_counters, config.task_start_samples, config.nearby_steps,
                              config.walk_rule)
    keyframes = None
    if config.keyframes_file:
        keyframes = [env.fresh(s) for _, s in load_states(config.keyframes_file, template, 'keyframe')]
    return template, env, keyframes


def run_to_the_end(env, service: CurriculumService, trl: TRLConfig, run_log: RunLog, logger, *, final_window: int,
                   tendency=None, keyframes=None, resume_data=None, template=None, keyframe_updates=None) -> str:
    """Returns how the run ended: 'done' (the task start mastered), 'failed' (the service's status says why) or
    'closed' (the node is shutting down). `resume_data`: curriculum.json's content (curriculum_files.read_resume),
    whose states are completed from `template`, the driver's reset state."""
    try:
        resume = None
        if resume_data is not None:
            resume = resume_point(resume_data, template, env.fresh)
            going_on = resume_data['status'] != 'done'
            measured = resume.extension.candidates if resume.extension is not None and going_on else 0
            service.resume_at(resume.phases_done, resume.current if going_on else (), measured)
            logger.info(f'resuming after phase {resume.phases_done} ({resume_data["status"]})'
                        + (f'; its extension goes on from {measured} candidates measured' if measured else ''))
        if resume_data is not None and resume_data['status'] == 'done':
            message = f'resumed a finished curriculum (phase {resume.phases_done})'
        else:
            def on_phase_start(start):
                run_log.phase_start(start, env)
                service.announce(start.step_size, start.keyframe_jumps, start.keyframes_left)

            def on_phase(record):
                training, measuring = service.env_steps(record.index)
                run_log.phase(record, (training, measuring))
                logger.info(f'phase {record.index} ({record.source}, x = {record.step_size}) trained in '
                            f'{record.iterations} episodes, mastered: {record.mastered}; env steps of its tickets: '
                            f'{training:,} training, {measuring:,} measuring candidates')

            result = run_curriculum(env, service, trl, tendency=tendency, keyframes=keyframes, on_phase=on_phase,
                                    on_phase_start=on_phase_start, on_checkpoint=run_log.resume, resume=resume,
                                    keyframe_updates=keyframe_updates)
            if result.status != 'done':
                run_log.failed()
                service.finish('failed', result.message)
                logger.error(f'curriculum failed: {result.message}')
                return 'failed'
            message = result.message
            run_log.resume(ResumePoint(len(result.phases) + (resume.phases_done if resume else 0),
                                       result.final_phase, 0.0, [], []), status='done')
        logger.info(f'{message}; training from the task start until {trl.mastery_threshold:.0%} of '
                    f'{final_window} episodes succeed')
        service.train_final(env.task_start_states())
        service.finish('done', f'{message}; the task start is mastered', env.task_start_states())
        logger.info('curriculum done')
        return 'done'
    except CurriculumClosed:
        return 'closed'
    except Exception as exc:  # a refused goal, a dead driver: the status says why, the node stays up
        message = f'{type(exc).__name__}: {exc}'
        logger.error(f'curriculum failed: {message}')
        try:
            run_log.failed()
        except (OSError, ValueError) as also:  # the run folder itself may be what failed
            logger.error(f'curriculum.json not marked failed: {also}')
        service.finish('failed', message)
        return 'failed'
