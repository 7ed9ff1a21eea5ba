"""The package's import graph, read from the source (every import statement, at module level
or inside a function): no cycle, and the results stage (analysis/, report.py) reaches no
training module, so reporting on a laptop never imports torch's training stack."""
import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "discor_platform"
RESULTS_STAGE = ("discor_platform.analysis", "discor_platform.report")
TRAINING = ("discor_platform.agents", "discor_platform.weighting", "discor_platform.trainer",
            "discor_platform.online_loop", "discor_platform.run",
            "discor_platform.lane", "discor_platform.lifecycle", "discor_platform.replay",
            "discor_platform.sources", "discor_platform.envs", "discor_platform.evaluation",
            "discor_platform.checkpoint", "discor_platform.threads", "discor_platform.tabular")


def _modules():
    mods = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = path
    return mods


def _owner(name, mods):
    """The module a dotted name lives in (a name imported from a module is not a module)."""
    while name and name not in mods:
        name = name.rpartition(".")[0]
    return name


def import_graph():
    mods = _modules()
    graph = {m: set() for m in mods}
    for mod, path in mods.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                subs = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in mods]
                # `from pkg import sub` imports the submodule (pkg/__init__ runs first, as for
                # every module of pkg, which is how packages work and no cycle of ours)
                targets = subs if len(subs) == len(node.names) else [base] + subs
            else:
                continue
            for t in targets:
                owner = _owner(t, mods)
                if owner and owner != mod and owner.startswith("discor_platform"):
                    graph[mod].add(owner)
    return graph


def _cycles(graph):
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _reachable(graph, start):
    seen, todo = set(), [start]
    while todo:
        for w in graph[todo.pop()]:
            if w not in seen:
                seen.add(w)
                todo.append(w)
    return seen


def test_the_graph_is_read_right():
    """The walk itself, on edges known to exist, so that an empty graph cannot pass."""
    graph = import_graph()
    assert "discor_platform.lane" in graph["discor_platform.run"]
    assert "discor_platform.config.errors" in graph["discor_platform.envs"]
    assert "discor_platform.rundir" in graph["discor_platform.analysis.collect"]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle():
    assert _cycles(import_graph()) == []


@pytest.mark.parametrize("stage", RESULTS_STAGE)
def test_the_results_stage_imports_no_training_code(stage):
    graph = import_graph()
    starts = [m for m in graph if m == stage or m.startswith(stage + ".")]
    assert starts
    reached = set().union(*(_reachable(graph, m) | {m} for m in starts))
    bad = sorted(m for m in reached if m.startswith(TRAINING) and
                 any(m == t or m.startswith(t + ".") for t in TRAINING))
    assert bad == [], f"{stage} reaches training modules {bad}"


def test_every_class_a_schema_names_imports_and_builds():
    """The schemas name their implementations by string (config/schema.py, weighting_schema.py):
    each must import and have ``build``; ``sources`` follows from which of them exist."""
    from hydra.utils import get_class

    from discor_platform.config.schema import ALGO_SCHEMAS, WEIGHTING_SCHEMAS

    for name, schema in ALGO_SCHEMAS.items():
        assert callable(get_class(schema.agent_class).build), name
    from discor_platform.weighting.base import Weighting
    from discor_platform.weighting.exact import ExactWeighting

    for name, schema in WEIGHTING_SCHEMAS.items():
        for source, path, base in (("online", schema.online_class, Weighting),
                                   ("exact", schema.exact_class, ExactWeighting)):
            if path is not None:  # the base of its mode: the protocol's defaults, the plug-ins' path
                assert issubclass(get_class(path), base) and callable(get_class(path).build), (name, path)
    # the one-mode distributions (tabular.md: replay is an exact-mode mixture; Unif(s, a) by 1/mu is sampled mode's)
    assert WEIGHTING_SCHEMAS["replay"].sources == ("exact",) and WEIGHTING_SCHEMAS["uniform_sa"].sources == ("online",)
    assert WEIGHTING_SCHEMAS["discor"].sources == ("exact", "online")


def test_the_metric_names_are_declared_once_for_writers_and_readers():
    """discor_platform/metrics.py imports nothing (torch-free); DisCor, the weights' statistics and
    the Monte-Carlo check write their names from it, and the report reads them from it."""
    tree = ast.parse((PACKAGE / "metrics.py").read_text())
    imports = [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]
    assert [getattr(n, "module", None) for n in imports] == ["__future__"]
    graph = import_graph()
    users = {m for m, targets in graph.items() if "discor_platform.metrics" in targets}
    assert {"discor_platform.weighting", "discor_platform.weighting.discor", "discor_platform.weighting.exact",
            "discor_platform.evaluation.error_tracking", "discor_platform.analysis.figures",
            "discor_platform.analysis.summary_table", "discor_platform.analysis.panels"} <= users
