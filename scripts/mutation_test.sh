#!/usr/bin/env bash
# Mutation testing of the pure core of trl_learning (a maintainer command, not part of CI):
#   scripts/mutation_test.sh              run mutmut on the core modules with their unit tests, print the score
#   scripts/mutation_test.sh --report DIR print the score of an earlier run (DIR as printed by that run)
# Env: MUT_WORKDIR (default: a new /tmp/trl-mut-XXXX), MUT_PKGS (where mutmut is pip-installed, default
# /tmp/trl-mutmut-pkgs), MUT_JOBS (mutmut worker processes, default 1), MUT_ARGS (extra `mutmut run` args,
# mutant name globs such as 'trl_learning.kernel*'; default: the scored mutants, see SELECT below).
#
# Nothing in the work tree is touched: the package is installed as a symlink to it, so the modules, the tests
# and a [mutmut] setup.cfg are copied to the work dir and mutmut (which copies them again into ./mutants) runs
# there. mutmut is pinned and installed with `pip install --target` into MUT_PKGS, never into the project venv
# (and not in requirements.lock). It mutates whole files; for a3c.py the score counts only Worker.rollout, Worker.act,
# Worker.record and Worker.rewards (the A3C rollout), the rest of the file is listed apart; the loss is a3c_loss.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
MUTMUT_VERSION=3.8.1
# MUT_MODULES="a3c_loss trl_loop" scores only those (a rerun after a change to them)
read -r -a MODULES <<< "${MUT_MODULES:-kernel hybrid_reward phase_administrator keyframes trl_loop returns a3c a3c_loss}"
TESTS=(kernel hybrid_reward phase_administrator keyframes trl_loop variant_wiring returns a3c_glue mutation_gaps
       batched_worker)
A3C_METHODS='rollout|act|record|rewards'

set +u; . "$ROOT/env.sh"; set -u
PKGS="${MUT_PKGS:-/tmp/trl-mutmut-pkgs}"

report() {  # $1: the work dir of a run
  cd "$1/mutants"
  PYTHONPATH="$PKGS${PYTHONPATH:+:$PYTHONPATH}" A3C_METHODS="$A3C_METHODS" python - <<'EOF'
import json, os, re, sys
from pathlib import Path
from collections import Counter
sys.path.insert(0, os.environ.get('PYTHONPATH', '').split(':')[0])
from mutmut.stats import status_by_exit_code
methods = re.compile(r'xǁWorkerǁ(%s)__mutmut_' % os.environ['A3C_METHODS'])
rows = {}
for meta in sorted(Path('trl_learning').glob('*.py.meta')):
    data = json.loads(meta.read_text())
    for name, code in data.get('exit_code_by_key', {}).items():
        status = status_by_exit_code[code]
        mod = meta.name[:-len('.py.meta')]
        if mod == 'a3c':
            mod = 'a3c (Worker.rollout/act/record/rewards)' if methods.search(name) else 'a3c (rest, not scored)'
        rows.setdefault(mod, Counter())[status] += 1
        if status not in ('killed', 'caught by type check', 'not checked') and 'rest, not scored' not in mod:
            rows.setdefault('_survivors', Counter())[f'{status}: {name}'] += 1
cols = ['killed', 'survived', 'timeout', 'no tests', 'suspicious', 'segfault', 'not checked']
print(f"{'module':38}" + ''.join(f'{c:>12}' for c in cols) + f"{'score':>8}")
tot = Counter()
for mod in sorted(k for k in rows if k != '_survivors'):
    c = rows[mod]
    done = sum(v for k, v in c.items() if k != 'not checked')
    score = f"{100 * (c['killed'] + c['timeout']) / done:.1f}%" if done else '-'
    print(f'{mod:38}' + ''.join(f'{c[k]:>12}' for k in cols) + f'{score:>8}')
    if 'not scored' not in mod:
        tot.update(c)
done = sum(v for k, v in tot.items() if k != 'not checked')
print(f"{'TOTAL (scored)':38}" + ''.join(f'{tot[k]:>12}' for k in cols)
      + (f"{100 * (tot['killed'] + tot['timeout']) / done:.1f}%" if done else '-').rjust(8))
print('score = (killed + timeout) / checked. Not killed (see one with: cd %s && PYTHONPATH=%s:$PYTHONPATH '
      'python -m mutmut show NAME):' % (os.path.dirname(os.getcwd()), os.environ['PYTHONPATH'].split(':')[0]))
for line in sorted(rows.get('_survivors', {})):
    print('  ' + line)
EOF
}

if [[ "${1:-}" == --report ]]; then report "$2"; exit 0; fi

if ! PYTHONPATH="$PKGS" python -c "import mutmut, sys; sys.exit(mutmut.__version__ != '$MUTMUT_VERSION')" 2>/dev/null; then
  # --no-deps + the deps the project venv lacks, so that the venv's own pytest (and its plugins) run the tests.
  pip install -q --target "$PKGS" --no-deps "mutmut==$MUTMUT_VERSION" 'click>=8.4.2' 'libcst>=1.9.0' \
    'setproctitle>=1.3.7' 'textual>=1.0.0' rich markdown-it-py mdurl mdit-py-plugins linkify-it-py uc-micro-py \
    platformdirs pygments
fi

WORK="${MUT_WORKDIR:-$(mktemp -d /tmp/trl-mut-XXXX)}"
# A fresh copy of the sources and tests; the results of an earlier run in the same work dir (./mutants) are kept
# only if that copy is unchanged, so that a stopped run resumes and a changed tree is scored anew.
STAGE="$(mktemp -d "${TMPDIR:-/tmp}/trl-mut-stage-XXXX")"
mkdir -p "$STAGE/test" "$WORK"
cp -r "$ROOT/trl_learning/trl_learning" "$STAGE/trl_learning"
find "$STAGE/trl_learning" -name __pycache__ -prune -exec rm -rf {} +
for t in "${TESTS[@]}"; do
  [[ -f "$ROOT/trl_learning/test/test_$t.py" ]] && cp "$ROOT/trl_learning/test/test_$t.py" "$STAGE/test/"
done
if ! diff -rq -x __pycache__ "$STAGE/trl_learning" "$WORK/trl_learning" >/dev/null 2>&1 \
    || ! diff -rq -x __pycache__ "$STAGE/test" "$WORK/test" >/dev/null 2>&1; then
  rm -rf "$WORK/trl_learning" "$WORK/test" "$WORK/mutants"
  mv "$STAGE/trl_learning" "$STAGE/test" "$WORK/"
else
  echo "mutation_test: sources unchanged since the last run in $WORK: resuming it"
fi
rm -rf "$STAGE"
{
  echo '[mutmut]'
  echo 'source_paths = trl_learning'
  echo 'only_mutate ='
  for m in "${MODULES[@]}"; do echo "    trl_learning/$m.py"; done
  echo 'pytest_add_cli_args_test_selection ='
  for f in "$WORK"/test/test_*.py; do echo "    test/$(basename "$f")"; done
  echo 'pytest_add_cli_args ='
  echo '    -p'
  echo '    no:cacheprovider'
  # torch is not fork-safe once the stats run has used it: fork each mutant from a pytest-free server.
  echo 'process_isolation = forkserver'
  echo 'use_git_change_detection = false'
  # mutmut's default (15 x the covering tests' time) lets a mutant that loops forever hold the run for ~10 min
  # here (the trl_loop tests cover most modules); 3 x plus 10 s still lets a slow machine finish a clean run.
  echo 'timeout_multiplier = 3.0'
  echo 'timeout_constant = 10.0'
  echo '[tool:pytest]'
  echo 'timeout = 120'
} > "$WORK/setup.cfg"

cd "$WORK"
# The copy, not the installed (symlinked) work tree, is what the tests import: mutmut puts ./mutants first.
export PYTHONPATH="$PKGS${PYTHONPATH:+:$PYTHONPATH}"
echo "mutation_test: work dir $WORK"
rc=0
# shellcheck disable=SC2086
# Default selection: every mutant of the core modules, of a3c.py only the scored methods' (the rest is not run).
SELECT=()
for m in "${MODULES[@]}"; do [[ $m == a3c ]] || SELECT+=("trl_learning.$m.*"); done
for f in ${A3C_METHODS//|/ }; do SELECT+=("trl_learning.a3c.x*Worker*${f}__mutmut_*"); done
# shellcheck disable=SC2086
nice -n 10 python -m mutmut run --max-children "${MUT_JOBS:-1}" ${MUT_ARGS:-"${SELECT[@]}"} || rc=$?
report "$WORK"
echo "mutation_test: work dir $WORK (mutmut exit $rc)"
exit "$rc"
