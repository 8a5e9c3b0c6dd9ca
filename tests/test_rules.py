"""Every rule of ``rules/*.smk`` declares what DESIGN.md asks of a rule (log, benchmark, threads, resources with
``mem_mb`` and ``runtime``, conda), and quotes every parameter it puts on a command line (``{params.x:q}``)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from tests.conftest import REPO, TEST_CONFIG, run_snakemake, write_config

RULES = REPO / "rules"
HEAD = re.compile(r"^(?:local)?(?:rule|checkpoint)\s+(\w+)\s*:|^use rule (\w+) as (\w+) with\s*:", re.M)
REQUIRED = ("log", "benchmark", "threads", "resources", "conda")


def parse_rules(text: str) -> dict[str, dict[str, str]]:
    """rule -> {directive: its text (the lines below it, or the rest of its line)} of a .smk file (a ``use rule X as
    Y with:`` rule: X's directives, with those it lists replaced)."""
    rules = {}
    heads = list(HEAD.finditer(text))
    for k, m in enumerate(heads):
        body = text[m.end() : heads[k + 1].start() if k + 1 < len(heads) else len(text)]
        # the rule ends at the first line back at column 0 (a def, another directive block, a comment)
        body = re.split(r"\n(?=\S)", body, maxsplit=1)[0]
        body = re.sub(r'^\s*""".*?"""', "", body, count=1, flags=re.S)  # the docstring
        directives, name = {}, None
        for line in body.splitlines():
            if d := re.match(r"^    (\w+):(.*)$", line):
                name = d.group(1)
                directives[name] = d.group(2).strip()
            elif name and line.startswith("        "):
                directives[name] += "\n" + line.strip()
        if m.group(1):
            rules[m.group(1)] = directives
        else:  # use rule X as Y with: Y is X with these directives replaced
            rules[m.group(3)] = {**rules[m.group(2)], **directives}
    return rules


def all_rules() -> dict[str, tuple[Path, dict[str, str]]]:
    return {r: (p, d) for p in sorted(RULES.glob("*.smk")) for r, d in parse_rules(p.read_text()).items()}


def shell_text(directive: str) -> str:
    """The command string of a ``shell:`` directive (adjacent string literals, comments dropped)."""
    lines = [line for line in directive.splitlines() if line and not line.startswith("#")]
    return ast.literal_eval("(" + "\n".join(lines) + ")")


def test_the_parser_finds_every_rule_snakemake_knows(tmp_path):
    write_config(tmp_path, TEST_CONFIG)
    out = run_snakemake(tmp_path, "--list-rules").stdout
    listed = {line.split()[0] for line in out.splitlines() if line and not line[0].isspace()}
    assert set(all_rules()) == listed - {"all"}


def test_the_parser_reads_directives():
    text = 'rule a:\n    """Doc\n    rule: not a directive"""\n    input:\n        x="1",\n    log:\n        "l"\n    threads: 2\n\n\ndef f():\n    log: 3\n'
    assert parse_rules(text) == {"a": {"input": '\nx="1",', "log": '\n"l"', "threads": "2"}}
    assert shell_text('\n"a {params.x:q}"\n# a comment\n" b"') == "a {params.x:q} b"


@pytest.mark.parametrize("rule", sorted(all_rules()))
def test_every_rule_declares_log_benchmark_threads_resources_and_conda(rule):
    path, d = all_rules()[rule]
    missing = [k for k in REQUIRED if k not in d]
    assert not missing, f"{path.name}: rule {rule} declares no {', '.join(missing)}"
    assert re.fullmatch(rf'"results/benchmarks/{rule}(/[^"]*)?\.tsv"', d["benchmark"].strip()), d["benchmark"]
    for key in ("mem_mb", "runtime"):
        assert re.search(rf"^{key}=", d["resources"], re.M), f"{path.name}: rule {rule} has no resource {key}"
    assert re.fullmatch(r'"\.\./envs/[\w.-]+\.ya?ml"', d["conda"].strip()), d["conda"]
    assert (REPO / "envs" / d["conda"].strip().strip('"').removeprefix("../envs/")).is_file()


def test_training_declares_a_gpu_resource():
    assert re.search(r"^gpu=", all_rules()["train"][1]["resources"], re.M)


@pytest.mark.parametrize("rule", sorted(r for r, (_, d) in all_rules().items() if "shell" in d))
def test_every_parameter_on_a_command_line_is_quoted(rule):
    path, d = all_rules()[rule]
    fields = re.findall(r"\{(params\.\w+)(:[^}]*)?\}", shell_text(d["shell"]))
    unquoted = [f for f, spec in fields if not spec.endswith("q")]
    assert not unquoted, f"{path.name}: rule {rule} puts {unquoted} on its command line unquoted (use {{x:q}})"
