"""Every rule's conda environment (``conda:``, for ``--sdm conda``) installs each third-party distribution that its
stage imports, directly or through the pose6daug modules it imports (inside functions too), pinned as
``pyproject.toml`` pins it, with pyproject's overrides (robosuite without mink and the GUI opencv-python)."""

from __future__ import annotations

import ast
import importlib.metadata
import re
import sys
import tomllib
from functools import cache
from pathlib import Path

import pytest
import yaml
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from tests.conftest import REPO
from tests.workflow_rules import NO_JOB, job_rules, workflow_rules

# Distributions a stage needs without importing them: pandas reads and writes parquet with pyarrow; robosuite's
# camera utilities import h5py without declaring it.
IMPLIED = {"pandas": ["pyarrow"], "robosuite": ["h5py"]}
OVERRIDDEN = {"mink", "opencv-python"}  # dropped from robosuite's requirements ([tool.uv] in pyproject.toml)


def rules() -> dict[str, tuple[Path, str]]:
    """Rule name -> (its conda env file, the module its ``python -m`` runs), as Snakemake parses the rules; a rule
    without a ``conda:`` env or a ``python -m`` command has no entry."""
    out = {}
    for name, r in job_rules().items():
        module = re.search(r"python -m ([\w.]+)", r["shell"] or "")
        if r["conda_file"] and module:
            out[name] = (Path(r["conda_file"]), module.group(1))
    return out


def _module_file(name: str) -> Path | None:
    p = REPO / Path(*name.split("."))
    for f in (p / "__init__.py", p.with_suffix(".py")):
        if f.exists():
            return f
    return None


def _optional_imports(tree: ast.AST) -> set[int]:
    """ids of the import statements inside ``try:`` blocks that handle ImportError (an optional dependency)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Try) and any(
            isinstance(h.type, ast.Name) and h.type.id in ("ImportError", "ModuleNotFoundError")
            for h in node.handlers
        ):
            out |= {
                id(n) for stmt in node.body for n in ast.walk(stmt) if isinstance(n, (ast.Import, ast.ImportFrom))
            }
    return out


@cache
def third_party_imports(module: str) -> frozenset[str]:
    """Top-level names of the non-stdlib imports of ``python -m module`` and every pose6daug module it imports
    (optional ones, guarded by ``except ImportError``, left out)."""
    assert _module_file(module), f"python -m {module}: no such module"
    main = module + ".__main__" if _module_file(module).name == "__init__.py" else module
    assert _module_file(main), f"python -m {module}: no {main}"
    todo, seen, found = [main], set(), set()
    while todo:
        name = todo.pop()
        path = _module_file(name)
        if name in seen or path is None:  # a name imported from a module, not a module
            continue
        seen.add(name)
        parts = name.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]  # importing a module runs its packages
        package = parts if path.name == "__init__.py" else parts[:-1]
        tree = ast.parse(path.read_text())
        optional = _optional_imports(tree)
        for node in ast.walk(tree):
            if id(node) in optional:
                continue
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = (
                    ".".join(package[: len(package) - node.level + 1] + [node.module or ""])
                    if node.level
                    else node.module
                )
                names = [base] + [f"{base}.{a.name}" for a in node.names]
            else:
                continue
            for n in names:
                top = n.split(".")[0]
                if top == "pose6daug":
                    todo.append(n)
                elif top and top != "__future__" and top not in sys.stdlib_module_names:
                    found.add(top)
    return frozenset(found)


def env_requirements(env: Path) -> tuple[dict[str, Requirement], set[str]]:
    """What an env file installs: its pip requirements by name, and the names installed without dependencies by
    its post-deploy script (``<env>.post-deploy.sh``, run by Snakemake after creating the env)."""
    spec = yaml.safe_load(env.read_text())
    reqs = {}
    for dep in spec["dependencies"]:
        for line in dep["pip"] if isinstance(dep, dict) else [re.split(r"[=<> ]", dep)[0]]:
            r = Requirement(line)
            reqs[canonicalize_name(r.name)] = r
    no_deps = set()
    script = env.with_name(env.stem + ".post-deploy.sh")
    if script.exists():
        for line in script.read_text().splitlines():
            words = line.split()
            if "install" in words and "--no-deps" in words:
                for w in words[words.index("install") + 1 :]:
                    if not w.startswith("-"):
                        r = Requirement(w)
                        reqs[canonicalize_name(r.name)] = r
                        no_deps.add(canonicalize_name(r.name))
    return reqs, no_deps


@cache
def _packages_distributions() -> dict[str, list[str]]:
    return importlib.metadata.packages_distributions()


def providers(top: str) -> list[str]:
    """The installed distributions that provide the import name ``top`` (any one of them will do)."""
    dists = _packages_distributions().get(top)
    assert dists, f"import {top!r}: no installed distribution provides it"
    return sorted({canonicalize_name(d) for d in dists})


RULES = rules()


def test_every_rule_is_covered():
    """Every rule Snakemake reads from the workflow runs a ``python -m`` module in a conda env that exists, and so
    is checked below; left out are only the ``NO_JOB`` rules, which run nothing."""
    uncovered = {
        name: f"{Path(r['snakefile']).relative_to(REPO)}: conda {r['conda']!r}, shell {r['shell']!r}"
        for name, r in workflow_rules().items()
        if name not in RULES and name not in NO_JOB
    }
    assert not uncovered, f"rules without a conda env or a python -m command: {uncovered}"
    assert set(RULES) == set(workflow_rules()) - set(NO_JOB)
    assert not any(workflow_rules()[name]["runs"] for name in NO_JOB), (
        "a rule left out as running nothing runs a job"
    )
    missing = {name: str(env) for name, (env, _) in RULES.items() if not env.is_file()}
    assert not missing, f"conda env files that do not exist: {missing}"


@pytest.mark.parametrize("rule", sorted(RULES))
def test_the_env_of_each_rule_installs_what_it_imports(rule):
    env, module = RULES[rule]
    reqs, _ = env_requirements(env)
    missing = []
    for top in sorted(third_party_imports(module)):
        dists = providers(top)
        if not set(dists) & set(reqs):
            missing.append(f"{' or '.join(dists)} (import {top})")
        missing += [f"{i} (for {d})" for d in dists for i in IMPLIED.get(d, []) if i not in reqs]
    assert not missing, f"rule {rule} ({module}): {env.relative_to(REPO)} lacks {missing}"


@pytest.mark.parametrize("env", sorted({env for env, _ in RULES.values()}), ids=lambda p: p.name)
def test_envs_are_pinned_like_pyproject(env):
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    pins = {canonicalize_name(r.name): r for r in map(Requirement, project["dependencies"])}
    reqs, no_deps = env_requirements(env)
    for name, r in reqs.items():
        if name in pins:
            assert (r.specifier, r.extras) == (pins[name].specifier, pins[name].extras), f"{env.name}: {r}"
    assert not OVERRIDDEN & set(reqs), f"{env.name} installs {OVERRIDDEN & set(reqs)}"
    if "robosuite" in reqs:  # its mink==0.0.5 needs numpy < 2: installed without its requirements, as uv does
        assert "robosuite" in no_deps, f"{env.name}: robosuite must be installed with --no-deps (post-deploy)"
        wanted = importlib.metadata.requires("robosuite")
        for r in map(Requirement, wanted):
            if canonicalize_name(r.name) not in OVERRIDDEN:
                assert canonicalize_name(r.name) in reqs, f"{env.name}: robosuite's requirement {r} is missing"
