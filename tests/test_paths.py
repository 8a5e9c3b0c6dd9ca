"""plan/paths.py is the one place that spells a ``results/`` path: no string in the package's code (docstrings, which
show command lines, aside) and no line of the rules or the Snakefile (comments aside) names one; and the patterns
the rules and the methods use fit together."""

from __future__ import annotations

import ast
import io
import tokenize

from pose6daug.core.methods import METHODS, VARIANTS
from pose6daug.plan import jobs, paths
from tests.conftest import REPO

PACKAGE = REPO / "pose6daug"


def _docstrings(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                ids.add(id(first.value))
    return ids


def _python_results_strings(path, root=REPO) -> list[str]:
    tree = ast.parse(path.read_text())
    docs = _docstrings(tree)
    return [
        f"{path.relative_to(root)}:{n.lineno}: {n.value!r}"
        for n in ast.walk(tree)
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs and "results/" in n.value
    ]


def _snakemake_results_strings(path, root=REPO) -> list[str]:
    """String tokens of a Snakemake file (its Python-like syntax tokenizes) that name results/; the rules'
    docstrings aside."""
    found = []
    tokens = list(tokenize.generate_tokens(io.StringIO(path.read_text()).readline))
    for k, tok in enumerate(tokens):
        if tok.type != tokenize.STRING or "results/" not in tok.string:
            continue
        docstring = tok.string.startswith('"""') and tokens[k - 1].type in (tokenize.INDENT, tokenize.NL, tokenize.NEWLINE)  # fmt: skip
        if not docstring:
            found.append(f"{path.relative_to(root)}:{tok.start[0]}: {tok.string}")
    return found


def test_only_paths_py_spells_a_results_path():
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path != PACKAGE / "plan" / "paths.py":
            offenders += _python_results_strings(path)
    for path in [REPO / "Snakefile", *sorted((REPO / "rules").glob("*.smk"))]:
        offenders += _snakemake_results_strings(path)
    assert not offenders, "spell these through pose6daug.plan.paths:\n" + "\n".join(offenders)


def test_the_check_sees_a_spelled_path(tmp_path):
    """The two scanners find a spelled path and pass over docstrings."""
    py = tmp_path / "m.py"
    py.write_text('"""Writes results/x."""\nOUT = "results/episodes/{ep}"\n')
    smk = tmp_path / "r.smk"
    smk.write_text('rule r:\n    """Writes results/x."""\n    output:\n        "results/x/{ep}",\n')
    assert _python_results_strings(py, tmp_path) == ["m.py:2: 'results/episodes/{ep}'"]
    assert _snakemake_results_strings(smk, tmp_path) == ['r.smk:4: "results/x/{ep}"']


def test_the_methods_folders_and_the_rules_patterns_agree():
    """Every method's folder is under results/, the ablation's variants match the variant rule's pattern, and the
    batch manifests sit in the swap's episode root."""
    for name in METHODS:
        folder = jobs.method_folder(name, "e0", "t0", 3)
        assert folder.startswith(f"{paths.RESULTS}/") and folder.endswith("/e0/t0/3"), folder
    for v in VARIANTS:
        assert jobs.method_folder(v, "e0", "t0", 3) == paths.ABLATION.format(
            variant=v, ep="e0", target="t0", seed=3
        )
    assert paths.method_folder(METHODS["mimicgen"].output, seed="{attempt}").endswith("/{ep}/{target}/{attempt}")
    assert paths.BATCH.format(ep="e0", batch=1).startswith(paths.AUGMENTED_ROOT.format(ep="e0") + "/")


def _constants(path) -> list[tuple[int, object]]:
    tree = ast.parse(path.read_text())
    docs = _docstrings(tree)
    return [(n.lineno, n.value) for n in ast.walk(tree) if isinstance(n, ast.Constant) and id(n) not in docs]


def _label_dicts(path) -> list[int]:
    """Lines of dict literals that spell segmentation labels (the keys ``background`` and ``robot``)."""
    keys = lambda d: {k.value for k in d.keys if isinstance(k, ast.Constant)}  # noqa: E731
    tree = ast.parse(path.read_text())
    return [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Dict) and {"background", "robot"} <= keys(n)]


def test_each_shared_file_is_named_in_one_module():
    """The poses stage's files are read and written only through swap/pose_files.py, a method's ``job.json`` only
    through core/io_utils.py, and the segmentation labels are spelled only in core/contract.py."""
    owners = {
        "poses.npz": "swap/pose_files.py",
        "poses.json": "swap/pose_files.py",
        "job.json": "core/io_utils.py",
    }
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = str(path.relative_to(PACKAGE))
        offenders += [f"{rel}:{line}: {value!r}" for line, value in _constants(path)
                      if value in owners and owners[value] != rel]  # fmt: skip
        if rel != "core/contract.py":
            offenders += [f"{rel}:{line}: segmentation labels" for line in _label_dicts(path)]
    assert not offenders, "name these through their module:\n" + "\n".join(offenders)


def test_the_one_place_check_sees_a_second_reader(tmp_path):
    py = tmp_path / "m.py"
    py.write_text('import numpy as np\nz = np.load(d / "poses.npz")\nL = {"background": 0, "robot": 1}\n')
    assert (2, "poses.npz") in _constants(py) and _label_dicts(py) == [3]
