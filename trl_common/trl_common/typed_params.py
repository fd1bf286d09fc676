"""Typed configs from parameter values, without ROS: the one reading of a config dataclass that both the nodes
(trl_common.ros.node_runtime.declare_config, from ROS parameters) and the embedded engine (from a parameter
file's section) use, so a value means the same and is refused the same way under either engine.

Each field of a config dataclass is documented once, by the string literal on the line after it; `field_docs`
reads those back (ROS parameter descriptions, CLI help).
"""
import ast
import dataclasses
import difflib
import inspect
import pathlib
import textwrap
from typing import Iterable, Mapping


def _body_docs(body) -> dict:
    docs = {}
    for node, nxt in zip(body, body[1:]):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and isinstance(nxt, ast.Expr) \
                and isinstance(getattr(nxt, 'value', None), ast.Constant) and isinstance(nxt.value.value, str):
            docs[node.target.id] = ' '.join(nxt.value.value.split())
    return docs


def field_docs(cls) -> dict:
    """The docstrings under a dataclass's fields (a string literal on the line after `x: int = 1`), by field name:
    the typed configs document each value once, and the nodes reuse that text as the ROS parameter description."""
    docs = {}
    for klass in reversed(cls.__mro__):  # fields a config inherits (DriverTimeoutParameters) are documented there
        if dataclasses.is_dataclass(klass):
            docs.update(_body_docs(ast.parse(textwrap.dedent(inspect.getsource(klass))).body[0].body))
    return docs


def source_field_docs(module: str, class_name: str) -> dict:
    """field_docs of a class read from its module's source, without importing the module (the CLI's --help
    should not wait for torch); its own fields only."""
    import importlib.util
    spec = importlib.util.find_spec(module)
    if spec is None or not spec.origin:
        raise ValueError(f'{module}: no source to read {class_name} from')
    tree = ast.parse(pathlib.Path(spec.origin).read_text())
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name == class_name:
            return _body_docs(node.body)
    raise ValueError(f'{module}: no class {class_name}')


def coerce(name: str, value, default):
    """A parameter value in the type of the field's default (ROS YAML gives 1 for 1.0, for instance)."""
    kind = type(default)
    try:
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise TypeError
            return value
        if isinstance(default, (int, float)):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError
            if kind is int and float(value) != int(value):
                raise TypeError
            return kind(value)
        if isinstance(default, str):
            if not isinstance(value, str):
                raise TypeError
            return value
        if isinstance(default, list):
            if value is None:
                return []
            return list(value)
    except (TypeError, ValueError, OverflowError):
        pass
    else:
        return value
    raise ValueError(f'parameter {name} = {value!r}: must be {kind.__name__} (like the default {default!r})')


def refuse_unknown(given: Iterable[str], known: Iterable[str], where: str) -> None:
    """ValueError naming the first key of `given` that is not in `known`, and the nearest known one."""
    known = list(known)
    for key in given:
        if key not in known:
            near = difflib.get_close_matches(key, known, n=1)
            hint = f'; did you mean {near[0]}?' if near else ''
            raise ValueError(f'{where}: unknown parameter {key!r}{hint}')


def from_params(cls, params: Mapping, prefix: str = '', skip: Iterable[str] = (), defaults=None):
    """`cls(**values)` from a parameter mapping (a section of a ROS parameter file), each value coerced as the
    node would (`coerce`), the fields it lacks at `defaults` (an instance; default: the class's own), then
    validate() when the config has one, its errors naming the parameter as the nodes' do. Keys the mapping holds
    beyond the fields are left to the caller (refuse_unknown)."""
    defaults = defaults if defaults is not None else cls()
    values = {}
    for field in dataclasses.fields(cls):
        if field.name in skip or field.name not in params:
            continue
        values[field.name] = coerce(prefix + field.name, params[field.name], getattr(defaults, field.name))
    config = dataclasses.replace(defaults, **values)
    if not hasattr(config, 'validate'):
        return config
    try:
        return config.validate()
    except ValueError as exc:
        raise ValueError(str(exc).replace(f'{cls.__name__}.', f'parameter {prefix}')) from exc
