"""No import cycle among the project's modules: the graph of every `import` and `from ... import` in every
module of the five packages (inside functions too: an import in a function is how a cycle hides) has no
strongly connected group of more than one module. Issue 30 found three, each closed by an import inside a
function (a3c / lane_eval, experiment / experiment_report, plots / train), and a fourth was embedded / train."""
import ast
import pathlib

from helpers.ros_proc import REPO

PACKAGES = ('trl_common', 'trl_sim', 'trl_learning', 'trl_tools', 'trl_driver_template')


def project_modules() -> dict:
    """Dotted name -> source file, for every module of the packages (a package is its __init__)."""
    out = {}
    for pkg in PACKAGES:
        for path in (REPO / pkg / pkg).rglob('*.py'):
            parts = path.relative_to(REPO / pkg).with_suffix('').parts
            out['.'.join(parts[:-1] if parts[-1] == '__init__' else parts)] = path
    return out


def imported(name: str, path: pathlib.Path, known) -> set:
    """The project modules `name` imports, anywhere in its source ('from a import b' counts a.b when that is
    a module, else a)."""
    package = name if path.name == '__init__.py' else name.rpartition('.')[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                parts = package.split('.')[:len(package.split('.')) - node.level + 1]
                base = '.'.join(parts + ([node.module] if node.module else []))
            found.add(base)
            found.update(f'{base}.{a.name}' for a in node.names)
    return {m for m in found if m in known and m != name}


def cycles(graph: dict) -> list:
    """The strongly connected groups of more than one module (Tarjan's algorithm, iterative)."""
    index, low, on_stack, stack, groups, counter = {}, {}, set(), [], [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter[0]
                    counter[0] += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[v] = min(low[v], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                group = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    group.append(w)
                    if w == v:
                        break
                if len(group) > 1:
                    groups.append(sorted(group))
    return groups


def test_the_project_modules_import_one_another_without_a_cycle():
    modules = project_modules()
    assert {'trl_learning.a3c', 'trl_tools.train', 'trl_tools.experiment_report'} <= set(modules)
    graph = {name: imported(name, path, modules) for name, path in modules.items()}
    assert 'trl_learning.lane_eval' in graph['trl_learning.a3c']  # the walk sees imports
    assert cycles(graph) == []


def test_the_cycle_finder_finds_a_cycle_through_an_import_in_a_function(tmp_path):
    graph = {'a': {'b'}, 'b': {'c'}, 'c': {'a'}, 'd': {'a'}, 'e': set()}
    assert cycles(graph) == [['a', 'b', 'c']]
    source = tmp_path / 'm.py'
    source.write_text('import os\n\ndef f():\n    from pkg.other import thing\n')
    assert imported('pkg.m', source, {'pkg.other', 'pkg.m'}) == {'pkg.other'}
