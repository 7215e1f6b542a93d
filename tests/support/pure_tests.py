"""The pure-core test files: the ones `make test-noble` runs without ROS, against the distro's
library versions (requirements-noble.lock).

Derived, not listed, so a new test of a pure module joins the run by itself: a test file is a
pure-core test when every boom_roll module it imports (anywhere in the file, or through the
`support` helpers it imports) is a pure module of tests/workspace/test_layering.py's PURE table
whose own import closure loads no ROS module, and it imports no ROS module nor asks for a ROS
fixture. `python tests/support/pure_tests.py` prints them, one per line, relative to the repo.
"""
from __future__ import annotations

import ast
import importlib.util
import sys
from functools import cache
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
TESTS = REPO / 'tests'
SRC = REPO / 'src'
# The purity check itself runs too: it imports every pure module in a fresh interpreter.
ALWAYS = ('tests/workspace/test_layering.py',)
# Top-level modules that come with the ROS wheels (or an apt ROS), absent from the noble venv.
ROS_MODULES = frozenset({'rclpy', 'rosidl_runtime_py', 'rosidl_parser', 'rpyutils', 'ament_index_python',
                         'builtin_interfaces', 'rcl_interfaces', 'rosgraph_msgs', 'catkin_pkg'})
ROS_FIXTURES = frozenset({'ros_context', 'ros_subprocess_env', 'spin'})


def is_ros_module(name: str) -> bool:
    top = name.split('.')[0]
    return top in ROS_MODULES or top.endswith('_msgs') or top.endswith('_interfaces')


def _layering_table() -> dict[str, frozenset[str]]:
    if str(TESTS) not in sys.path:  # run as a script: test_layering imports `support`
        sys.path.insert(0, str(TESTS))
    spec = importlib.util.spec_from_file_location('_layering', TESTS / 'workspace' / 'test_layering.py')
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return dict(module.PURE)


def _source_file(module: str) -> Path | None:
    """The file of a boom_roll or support module, or None (third party, stdlib)."""
    parts = module.split('.')
    if parts[0] == 'support':
        base = TESTS
    elif parts[0].startswith('boom_roll_'):
        base = SRC / parts[0]
    else:
        return None
    path = base.joinpath(*parts)
    for candidate in (path.with_suffix('.py'), path / '__init__.py'):
        if candidate.is_file():
            return candidate
    return None


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == 'TYPE_CHECKING') or (
        isinstance(test, ast.Attribute) and test.attr == 'TYPE_CHECKING')


def _imports(tree: ast.AST, module: str, anywhere: bool) -> set[str]:
    """Absolute module names imported in `tree`: at load time only (top level, outside
    `if TYPE_CHECKING:`), or `anywhere` (function bodies too)."""
    found: set[str] = set()

    def take(node: ast.AST) -> None:
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                source = _source_file(module)
                parts = module.split('.')
                is_package = source is not None and source.name == '__init__.py'
                package = parts if is_package and node.level == 1 else parts[:len(parts) - node.level + is_package]
                base = '.'.join([*package, *([base] if base else [])])
            found.add(base)
            # `from pkg import mod` imports pkg.mod when it is a module of ours
            found.update(f'{base}.{a.name}' for a in node.names if _source_file(f'{base}.{a.name}'))

    def walk(nodes: list[ast.stmt]) -> None:
        for node in nodes:
            if anywhere:
                for sub in ast.walk(node):
                    take(sub)
            elif isinstance(node, ast.If) and _is_type_checking(node):
                walk(node.orelse)
            elif isinstance(node, (ast.If, ast.Try)):
                walk(node.body)
                walk(node.orelse)
                for handler in getattr(node, 'handlers', []):
                    walk(handler.body)
                walk(getattr(node, 'finalbody', []))
            else:
                take(node)

    walk(tree.body if isinstance(tree, ast.Module) else [])
    return {name for name in found if name}


@cache
def load_closure(module: str) -> frozenset[str]:
    """Every module that importing `module` loads, as far as our own sources tell."""
    seen: set[str] = set()
    stack = [module]
    while stack:
        name = stack.pop()
        if name in seen:
            continue
        seen.add(name)
        parts = name.split('.')
        stack.extend('.'.join(parts[:i]) for i in range(1, len(parts)))  # parent packages load first
        path = _source_file(name)
        if path is not None:
            stack.extend(_imports(ast.parse(path.read_text(), str(path)), name, anywhere=False))
    return frozenset(seen)


def noble_runnable_pure_modules() -> frozenset[str]:
    """The pure modules whose load closure holds no ROS module."""
    return frozenset(m for m in _layering_table() if not any(is_ros_module(n) for n in load_closure(m)))


def _ours(name: str) -> bool:
    return name.split('.')[0].startswith('boom_roll_')


def why_not_pure(path: Path, runnable: frozenset[str]) -> str | None:
    """None for a pure-core test file, else the reason it is not one."""
    tree = ast.parse(path.read_text(), str(path))
    direct = _imports(tree, 'tests', anywhere=True)
    via_support = {n for s in direct if s.split('.')[0] == 'support' for n in load_closure(s)}
    imported = direct | via_support
    ros = sorted(n for n in imported if is_ros_module(n))
    if ros:
        return f'imports {ros[0]}'
    packages = {n.split('.')[0] for n in runnable}
    ours = {n for n in imported if _ours(n) and _source_file(n) is not None
            and not (n in packages and _source_file(n).name == '__init__.py')}
    impure = sorted(ours - runnable)
    if impure:
        return f'imports {impure[0]}, not a pure module (test_layering.PURE) runnable without ROS'
    if not ours:
        return 'imports no pure module'
    fixtures = {a.arg for node in ast.walk(tree) if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                for a in node.args.args} & ROS_FIXTURES
    if fixtures:
        return f'asks for the ROS fixture {sorted(fixtures)[0]}'
    return None


def pure_test_files() -> list[str]:
    runnable = noble_runnable_pure_modules()
    chosen = {str(p.relative_to(REPO)) for p in sorted(TESTS.rglob('test_*.py'))
              if 'benchmarks' not in p.parts and why_not_pure(p, runnable) is None}
    return sorted(chosen | set(ALWAYS))


if __name__ == '__main__':
    if sys.argv[1:] == ['--why']:
        runnable = noble_runnable_pure_modules()
        for p in sorted(TESTS.rglob('test_*.py')):
            print(f'{p.relative_to(REPO)}: {why_not_pure(p, runnable) or "pure"}')
    else:
        print('\n'.join(pure_test_files()))
