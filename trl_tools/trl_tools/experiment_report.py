"""An experiment's report (no rclpy): runs.csv, summary.md and the figures, each made from the run folders alone.

runs.csv: one row per finished run, RUN_FIELDS. steps_to_80: env steps of the first task-start evaluation at
or above the mastery threshold (80 % by default; the threshold is in the column mastery_threshold), empty when
none reached it within the budget. final_success: the final evaluation from the task start (summary.json; a run
that ended without one: empty).
summary.md: per task and variant, mean +- std over seeds (population std, over the seeds that have the value;
steps_to_80 says how many seeds reached it).
Figures (matplotlib, PNG and SVG): per task, each variant's mean task-start success over seeds with a +-1 std
band, env steps on x. Each seed's curve is put on the grid of evaluation marks (a point made at env step s
belongs to the mark floor(s / eval_every_steps) * eval_every_steps; a mark without a point keeps the value
before it), the grid running to the experiment's step budget; a run that stopped before it (mastered, or cut
short by its time budget: runs.csv's `ended` says which) keeps its last value there, as its policy stopped
changing then. A task whose curves measure progress (Mario's completion degree, mean_progress) gets the same
figure of it, <task>-task-start-completion.
transfer.csv and transfer.md (an experiment with transfer tasks: mario-table): each run's final evaluation on
its own task and on every transfer task, and their mean +- std per variant next to the paper's numbers.
"""
import csv
import json
import math
import pathlib
from typing import Dict, List, Optional

import numpy as np

from trl_tools.experiment_catalog import EXPERIMENTS, run_name

RUN_FIELDS = ['experiment', 'task', 'variant', 'seed', 'steps_to_80', 'final_success', 'wall_s', 'env_steps',
              'mastery_threshold', 'exit_code', 'ended', 'engine']
OLD_ENGINE = 'suite'  # the engine of runs made before runs.csv and summary.json named it: the node suite's


def _json(path: pathlib.Path) -> Optional[dict]:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def eval_every(run_dir: pathlib.Path) -> int:
    from trl_tools import launch_plan
    cfg = launch_plan.read_run_config(run_dir)
    from trl_learning.policy_config import PolicyNodeConfig
    return cfg.typed(PolicyNodeConfig, 'policy_node').eval_every_steps


def run_row(run_dir: pathlib.Path) -> Dict:
    """runs.csv's row of one run, from its folder: experiment_run.json (written by the runner), summary.json
    (trl train's, when the final evaluation ran) and task_start_eval.csv."""
    from trl_learning.task_start_eval import CURVE_FILE, read_curve, steps_to_reach
    meta = _json(run_dir / 'experiment_run.json')
    if meta is None:
        raise ValueError(f'{run_dir / "experiment_run.json"}: missing or corrupt; not a finished experiment run')
    summary = _json(run_dir / 'summary.json') or {}
    threshold = float(summary.get('mastery_threshold', _threshold(run_dir)))
    curve = read_curve(run_dir / CURVE_FILE)
    reached = steps_to_reach(curve, threshold)
    metrics_steps = summary.get('env_steps')
    if metrics_steps is None:
        metrics_steps = curve[-1].env_steps if curve else 0
    return {'experiment': meta['experiment'], 'task': meta['task'], 'variant': meta['variant'],
            'seed': int(meta['seed']), 'steps_to_80': '' if reached is None else reached,
            'final_success': round(float(summary['eval_success_rate']), 4) if 'eval_success_rate' in summary else '',
            'wall_s': meta['wall_s'], 'env_steps': int(metrics_steps), 'mastery_threshold': threshold,
            'exit_code': meta['exit_code'], 'ended': summary.get('ended', 'no final evaluation (see the run log)'),
            'engine': summary.get('engine') or meta.get('engine') or OLD_ENGINE}


def _threshold(run_dir: pathlib.Path) -> float:
    from trl_tools import launch_plan
    return launch_plan.mastery_threshold(launch_plan.read_run_config(run_dir))


def read_runs(results: pathlib.Path) -> List[Dict]:
    try:
        with open(results / 'runs.csv', newline='') as f:
            return [row for row in csv.DictReader(f) if row.get('seed', '').strip().isdigit()]
    except FileNotFoundError:
        return []


def append_run(results: pathlib.Path, row: Dict) -> None:
    """One row more in runs.csv; a file of an older header (before the engine column) is rewritten first, its
    rows' engine the node suite's."""
    path = results / 'runs.csv'
    new = not path.exists() or path.stat().st_size == 0
    if not new:
        with open(path, newline='') as f:
            header, old = next(csv.reader(f), []), None
        if header != RUN_FIELDS:
            with open(path, newline='') as f:
                old = list(csv.DictReader(f))
            with open(path, 'w', newline='') as f:
                writer = csv.DictWriter(f, RUN_FIELDS)
                writer.writeheader()
                writer.writerows({**{k: r.get(k, '') for k in RUN_FIELDS}, 'engine': r.get('engine') or OLD_ENGINE}
                                 for r in old)
    with open(path, 'a', newline='') as f:
        writer = csv.DictWriter(f, RUN_FIELDS)
        if new:
            writer.writeheader()
        writer.writerow(row)


def _numbers(rows: List[Dict], key: str) -> List[float]:
    out = []
    for r in rows:
        v = str(r.get(key, '')).strip()
        if v:
            out.append(float(v))
    return out


def summary_table(rows: List[Dict]) -> List[Dict]:
    """Per (task, variant) in first-seen order: seeds, reached (seeds with a steps_to_80), the mean and std of
    steps_to_80, final_success and wall_s over the seeds that have them."""
    groups: Dict = {}
    for r in rows:
        groups.setdefault((r['task'], r['variant']), []).append(r)
    table = []
    for (task, variant), rs in groups.items():
        engines = ', '.join(dict.fromkeys(r.get('engine') or OLD_ENGINE for r in rs))
        steps, final, wall = _numbers(rs, 'steps_to_80'), _numbers(rs, 'final_success'), _numbers(rs, 'wall_s')
        table.append({'task': task, 'variant': variant, 'engine': engines, 'seeds': len(rs), 'reached': len(steps),
                      'steps_to_80': (float(np.mean(steps)), float(np.std(steps))) if steps else None,
                      'final_success': (float(np.mean(final)), float(np.std(final))) if final else None,
                      'wall_s': (float(np.mean(wall)), float(np.std(wall))) if wall else None})
    return table


def write_summary(results: pathlib.Path, rows: List[Dict]) -> pathlib.Path:
    plan = _json(results / 'experiment.json') or {}
    lines = [f'# Experiment {plan.get("experiment", results.name)}', '',
             f'Budget {int(plan.get("budget_steps", 0)):,} env steps per run; seeds {plan.get("seeds")}. '
             'Mean +- std over seeds (std over the seeds that have the value); steps to 80 %: env steps to the '
             'first task-start evaluation at or above the mastery threshold, over the seeds that reached it. '
             'Made from runs.csv by trl_tools.experiment_report.', '',
             '| task | variant | engine | seeds | reached 80 % | env steps to 80 % | final task-start success '
             '| wall s |',
             '| --- | --- | --- | --- | --- | --- | --- | --- |']

    def fmt(pair, spec):
        return '-' if pair is None else f'{pair[0]:{spec}} +- {pair[1]:{spec}}'
    for t in summary_table(rows):
        lines.append(f'| {t["task"]} | {t["variant"]} | {t["engine"]} | {t["seeds"]} | '
                     f'{t["reached"]}/{t["seeds"]} | '
                     f'{fmt(t["steps_to_80"], ",.0f")} | {fmt(t["final_success"], ".2f")} | '
                     f'{fmt(t["wall_s"], ".0f")} |')
    path = results / 'summary.md'
    path.write_text('\n'.join(lines) + '\n')
    return path


def grid_curve(points, every: int, end: int, measure: str = 'success_rate') -> np.ndarray:
    """A seed's task-start success (or another CurvePoint field: mean_progress) on the marks every, 2 every, ...
    <= end (see the module docstring)."""
    marks = np.arange(every, end + 1, every)
    values = np.full(len(marks), np.nan)
    for p in points:
        k = int(p.env_steps // every) - 1
        if 0 <= k < len(marks):
            values[k] = getattr(p, measure)  # the last point of a mark wins
    last = np.nan
    for k in range(len(values)):
        if math.isnan(values[k]):
            values[k] = last
        last = values[k]
    return values


MEASURES = {'success_rate': ('task-start success', 'success from the task start', 'task-start-success'),
            'mean_progress': ('completion degree', 'completion degree from the task start',
                              'task-start-completion')}


def write_figures(results: pathlib.Path, rows: List[Dict]) -> List[pathlib.Path]:
    """Per task, the task-start success figure; for a task whose curves measure progress (Mario), the
    completion-degree figure too."""
    from trl_learning.task_start_eval import CURVE_FILE, read_curve
    written = []
    for task in dict.fromkeys(r['task'] for r in rows):
        written += _figure(results, rows, task, 'success_rate')
        points = [p for r in rows if r['task'] == task
                  for p in read_curve(results / run_name(task, r['variant'], int(r['seed'])) / CURVE_FILE)]
        if any(not math.isnan(p.mean_progress) for p in points):
            written += _figure(results, rows, task, 'mean_progress')
    return written


def _figure(results: pathlib.Path, rows: List[Dict], task: str, measure: str) -> List[pathlib.Path]:
    import matplotlib
    import matplotlib.ticker
    matplotlib.use('Agg')  # files only, no display
    from matplotlib import pyplot as plt

    from trl_learning.task_start_eval import CURVE_FILE, read_curve
    written = []
    ylabel, title, stem = MEASURES[measure]
    budget = int((_json(results / 'experiment.json') or {}).get('budget_steps', 0))
    fig, ax = plt.subplots(figsize=(7, 4.2))
    threshold = 0.8
    for variant in dict.fromkeys(r['variant'] for r in rows if r['task'] == task):
        rs = [r for r in rows if r['task'] == task and r['variant'] == variant]
        curves = []
        every = end = 0
        for r in rs:
            run_dir = results / run_name(task, variant, int(r['seed']))
            every = eval_every(run_dir)
            end = max(end, budget, int(r['env_steps']), *(p.env_steps for p in read_curve(run_dir / CURVE_FILE)))
            threshold = float(r['mastery_threshold'])
        for r in rs:
            points = read_curve(results / run_name(task, variant, int(r['seed'])) / CURVE_FILE)
            curves.append(grid_curve(points, every, end, measure))
        if not curves or not len(curves[0]):
            continue
        stack = np.vstack(curves)
        with np.errstate(all='ignore'):
            mean, std = np.nanmean(stack, axis=0), np.nanstd(stack, axis=0)
        x = np.arange(every, every * (len(mean) + 1), every)[:len(mean)]
        ax.plot(x, mean, label=f'{variant} ({len(rs)} seed{"s" if len(rs) > 1 else ""})')
        ax.fill_between(x, np.clip(mean - std, 0, 1), np.clip(mean + std, 0, 1), alpha=0.2)
    if measure == 'success_rate':
        ax.axhline(threshold, color='grey', linestyle=':', linewidth=1)
    ax.set_xlabel('env steps')
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f'{v:,.0f}'))
    ax.set_ylabel(ylabel)
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f'{task}: {title} (mean +- 1 std over seeds)')
    ax.legend(loc='best')
    fig.tight_layout()
    for ext in ('png', 'svg'):
        path = results / f'{task}-{stem}.{ext}'
        fig.savefig(path, dpi=120)
        written.append(path)
    plt.close(fig)
    return written


TRANSFER_FIELDS = ['task', 'variant', 'seed', 'eval_task', 'episodes', 'success_rate', 'mean_progress']


def transfer_rows(results: pathlib.Path, rows: List[Dict]) -> List[Dict]:
    """transfer.csv's rows, for an experiment with transfer tasks (experiment_catalog.Experiment.transfer): per finished
    run, its final evaluation on its own task (eval.json) and on each transfer task (eval-<task>.json); a missing
    evaluation gives empty values."""
    from trl_tools.run_end import eval_file
    exp = EXPERIMENTS.get((_json(results / 'experiment.json') or {}).get('experiment'))
    if exp is None or not exp.transfer:
        return []
    out = []
    for r in rows:
        run_dir = results / run_name(r['task'], r['variant'], int(r['seed']))
        for other in [r['task'], *exp.transfer]:
            got = _json(run_dir / eval_file(None if other == r['task'] else other)) or {}
            progress = got.get('mean_progress')
            out.append({'task': r['task'], 'variant': r['variant'], 'seed': int(r['seed']), 'eval_task': other,
                        'episodes': got.get('episodes', ''),
                        'success_rate': '' if 'success_rate' not in got else round(float(got['success_rate']), 4),
                        'mean_progress': '' if progress is None else round(float(progress), 4)})
    return out


def write_transfer(results: pathlib.Path, rows: List[Dict]) -> List[pathlib.Path]:
    """transfer.csv and transfer.md (mean +- std over seeds per variant and evaluated task: the completion degree
    where the task measures one, else the success rate; the paper's numbers beside them); nothing for an
    experiment without transfer tasks."""
    table = transfer_rows(results, rows)
    if not table:
        return []
    csv_path = results / 'transfer.csv'
    with open(csv_path, 'w', newline='') as f:
        writer = csv.DictWriter(f, TRANSFER_FIELDS)
        writer.writeheader()
        writer.writerows(table)
    exp = EXPERIMENTS[(_json(results / 'experiment.json') or {})['experiment']]
    tasks = list(dict.fromkeys(t['eval_task'] for t in table))
    lines = [f'# Experiment {exp.name} ({exp.paper}): each policy evaluated on {", ".join(tasks)}', '',
             'Completion degree (the fraction of the level from its start to its end, the flagpole or 1-2\'s exit '
             'pipe, that Mario covered by the episode\'s end, 1 for an episode that reached the flag: '
             'trl_sim.mario.progress_span; the success rate where a task measures no progress), '
             'mean +- std over seeds; in brackets the paper\'s. Made from the run folders\' eval*.json by '
             'trl_tools.experiment_report.', '',
             '| variant | seeds | ' + ' | '.join(tasks) + ' |',
             '| --- | --- | ' + ' | '.join('---' for _ in tasks) + ' |']
    for variant in dict.fromkeys(t['variant'] for t in table):
        cells = []
        for task in tasks:
            got = [t for t in table if t['variant'] == variant and t['eval_task'] == task]
            values = _numbers(got, 'mean_progress') or _numbers(got, 'success_rate')
            cell = f'{100 * np.mean(values):.0f} +- {100 * np.std(values):.0f} %' if values else '-'
            paper = exp.paper_numbers.get(variant, {}).get(task)
            cells.append(cell + (f' ({100 * paper:.0f} %)' if paper is not None else ''))
        seeds = len({t['seed'] for t in table if t['variant'] == variant})
        lines.append(f'| {variant} | {seeds} | ' + ' | '.join(cells) + ' |')
    md_path = results / 'transfer.md'
    md_path.write_text('\n'.join(lines) + '\n')
    return [csv_path, md_path]


def write_report(results: pathlib.Path) -> List[pathlib.Path]:
    rows = read_runs(results)
    return [write_summary(results, rows), *write_figures(results, rows), *write_transfer(results, rows)]
