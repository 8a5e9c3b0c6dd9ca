"""The documentation against the code, fact by fact: each preset's row in ``docs/presets.md`` against its validated
configuration; every file, module, command line, make target, rule and config key that ``README.md`` and ``docs/``
name exists; the README's Layout tree against the package and the rules; the README's length; and every headline
number against the file its line links."""

from __future__ import annotations

import ast
import math
import re
from pathlib import Path

import pytest

from pose6daug.objects.library import library_specs
from pose6daug.plan import jobs
from pose6daug.plan.config import load_schema, workflow_config
from tests.conftest import REPO
from tests.test_layout import LAYERS
from tests.workflow_rules import workflow_rules

README = (REPO / "README.md").read_text()
DOCS = {p.relative_to(REPO): p.read_text() for p in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]}
PRESETS = REPO / "workflow" / "presets"
MAX_README_LINES = 250
FILE_SUFFIXES = (".json", ".npz", ".png", ".md", ".csv", ".parquet", ".mp4", ".glb", ".xml", ".yaml", ".pt")


# --- the presets' table -----------------------------------------------------------------------------------------
def load(preset: str, tmp_path: Path) -> dict:
    if preset == "default":
        return workflow_config({}, REPO, PRESETS)
    return workflow_config({"preset": preset}, tmp_path, PRESETS)


def presets_table() -> dict[str, dict[str, str]]:
    """preset -> column -> cell, from the one table of docs/presets.md."""
    lines = [line for line in (REPO / "docs" / "presets.md").read_text().splitlines() if line.startswith("|")]
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines]
    header, rows = cells[0], cells[2:]
    return {row[0]: dict(zip(header, row, strict=True)) for row in rows}


def _num(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def preset_row(cfg: dict) -> dict[str, str]:
    """Every column of the presets' table as the configuration gives it."""
    geo, ev, tr, fd = cfg["scene"]["geometry"], cfg["evaluation"], cfg["training"], cfg["failure_driven"]
    pool = jobs.eval_objects(cfg)
    seen = set(jobs.policy_seen_objects(cfg, ev["base_policy"]))
    split = {o: library_specs(cfg["objects"])[o]["split"] for o in pool}
    unseen_id = [o for o in pool if o not in seen and split[o] == "id"]
    ood = [o for o in pool if split[o] == "ood"]
    policies = tr["policies"]
    trained = [p for p in policies if not jobs.is_expert(cfg, p)]
    continued = sorted({(jobs.train_params(cfg, p)["steps"], jobs.train_params(cfg, p)["lr"])
                        for p in trained if policies[p].get("init")})  # fmt: skip
    return {
        "library objects": str(len(library_specs(cfg["objects"]))),
        "source episodes": str(len(cfg["episodes"])),
        "placement region (cm)": " x ".join(
            str(round(100 * (r[1] - r[0]))) for r in (geo["region_x"], geo["region_y"])
        ),
        "yaw (+- deg)": str(round(math.degrees(max(map(abs, geo["yaw_range"]))))),
        "static swap targets x seeds": f"{len(cfg['swap']['targets'])} x {len(cfg['swap']['seeds'])}",
        "source episodes per hard object": "all"
        if fd["per_object"] in (None, 0, "all")
        else str(fd["per_object"]),
        "augmented episodes per hard pair (or object)": f"{fd['episodes_per_object']} per object"
        if fd["episodes_per_object"]
        else str(len(fd["seeds"])),
        "MimicGen-style attempts per pair": str(cfg["baselines"]["mimicgen"]["attempts"]),
        "evaluation pool": f"{len(pool)}: {len(seen & set(pool))} seen, {len(unseen_id)} unseen ID, {len(ood)} OOD",
        "trained policies": f"{len(trained)}" + (" + expert" if len(trained) < len(policies) else ""),
        "base policy steps": str(jobs.train_params(cfg, ev["base_policy"])["steps"]),
        "continued policies: steps at lr": ", ".join(f"{s} at {_num(lr)}" for s, lr in continued) or "none",
        "training seeds": str(len(tr["seeds"])),
        "rollouts per policy, training seed and object": str(ev["params"]["n"] * len(ev["seeds"])),
        "quality frame stride": str(cfg["quality"]["frame_stride"]),
        "image (px)": f"{cfg['render']['width']} x {cfg['render']['height']}",
        "fps": str(cfg["scene"]["fps"]),
    }


def test_the_presets_table_names_every_preset():
    assert set(presets_table()) == {"default"} | {p.stem for p in PRESETS.glob("*.yaml")}


@pytest.mark.parametrize("preset", sorted(presets_table()))
def test_each_presets_row_is_its_configuration(preset, tmp_path):
    row, expected = presets_table()[preset], preset_row(load(preset, tmp_path))
    wrong = {col: (row.get(col), value) for col, value in expected.items() if row.get(col) != value}
    assert not wrong, f"docs/presets.md, row {preset}: column: (the table's, the config's) {wrong}"


# --- what the documentation names exists -------------------------------------------------------------------------
def defined_names(path: Path) -> set[str]:
    names = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                names |= {n.id for n in ast.walk(t) if isinstance(n, ast.Name)}
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names |= {(a.asname or a.name).split(".")[0] for a in node.names}
    return names


def module_file(dotted: str) -> Path | None:
    base = REPO / Path(*dotted.split("."))
    return next((p for p in (base.with_suffix(".py"), base / "__init__.py") if p.is_file()), None)


def named(pattern: str, flags=0) -> list[tuple[Path, str]]:
    return sorted({(doc, m) for doc, text in DOCS.items() for m in re.findall(pattern, text, flags)})


def test_every_module_and_name_the_documentation_names_exists():
    wrong = []
    found = named(r"\bpose6daug(?:\.[A-Za-z_]\w*)+")
    assert len(found) > 20
    for doc, name in found:
        parts = name.split(".")
        k = max(i for i in range(1, len(parts) + 1) if module_file(".".join(parts[:i])))
        rest = parts[k:]
        if rest and rest[0] not in defined_names(module_file(".".join(parts[:k]))):
            wrong.append(f"{doc}: {name}")
    assert not wrong, f"modules or names that do not exist: {wrong}"


def test_every_file_and_command_line_the_documentation_names_exists():
    found = named(r"\b((?:pose6daug|benchmarks|scripts|tests|workflow|rules|envs|docs)/[\w./-]*\w)")
    # repo ids like pose6daug/swap are not files
    missing = [f"{doc}: {p}" for doc, p in found
               if (not p.startswith("pose6daug/") or p.endswith(".py")) and not (REPO / p).exists()]  # fmt: skip
    assert not missing, f"files that do not exist: {missing}"
    for doc, module in named(r"python -m ((?:pose6daug|tests)(?:\.\w+)+)"):
        f = module_file(module)
        assert f and (f.name != "__init__.py" or (f.parent / "__main__.py").is_file()), f"{doc}: {module}"


def test_every_make_target_and_rule_the_documentation_names_exists():
    makefile = (REPO / "Makefile").read_text()
    targets = set(re.findall(r"^([a-z][\w-]*):", makefile, re.M))
    wrong = [f"{doc}: make {t}" for doc, t in named(r"(?:^|`)make ([a-z][\w-]*)", re.M) if t not in targets]
    rules = set(workflow_rules())
    wrong += [f"{doc}: rule {r}" for doc, r in named(r"(?<![-\w])(?:rules?|checkpoint) `(\w+)`") if r not in rules]
    wrong += [f"{doc}: {r}" for doc, r in named(r"`(rules\.\w+\.\w+(?:\.\w+)?)`")]  # plan/paths.py names the paths
    assert not wrong, f"make targets or rules that do not exist: {wrong}"


def schema_has(key: str, schema: dict) -> bool:
    """Whether a dotted config key is in the schema (under a map, any name is a key)."""
    node = schema
    for part in key.split("."):
        props = node.get("properties", {})
        if part in props:
            node = props[part]
        elif part.isdigit() and "items" in node:
            node = node["items"]
        elif isinstance(node.get("additionalProperties"), dict):
            node = node["additionalProperties"]
        else:
            return False
    return True


def test_every_config_key_the_documentation_names_exists():
    schema = load_schema()
    sections = set(schema["properties"])
    keys = [
        (doc, k)
        for doc, k in named(r"`([a-z_]+(?:\.[a-z_0-9]+)+)(?:[:=][^`]*)?`")
        if k.split(".")[0] in sections and not k.endswith(FILE_SUFFIXES)
    ]
    assert len(keys) > 20
    wrong = [f"{doc}: {k}" for doc, k in keys if not schema_has(k, schema)]
    assert not wrong, f"config keys not in workflow/schemas/config.schema.yaml: {wrong}"


# --- the README --------------------------------------------------------------------------------------------------
def test_the_readme_is_short():
    assert len(README.splitlines()) < MAX_README_LINES


def headline_lines() -> list[str]:
    block = README.split("<!-- headline-results:begin -->")[1].split("<!-- headline-results:end -->")[0]
    return [" ".join(item.split()) for item in re.split(r"\n- ", block)[1:]]


def numbers(text: str) -> list[str]:
    """The measured numbers of a text: decimals and exponents (counts and ids aside)."""
    return re.findall(r"(?<![\w.])-?\d+\.\d+(?:e-?\d+)?|(?<![\w.])\d+e-\d+", text)


def matches(shown: str, values: list[float]) -> bool:
    """Whether a number as printed is one of the values, to the digits printed."""
    x = float(shown)
    if "e" in shown:
        return any(math.isclose(x, v, rel_tol=5e-3) for v in values)
    digits = len(shown.split(".")[1])
    return any(abs(v - x) <= 0.5 * 10**-digits + 1e-12 for v in values)


def test_every_headline_number_is_in_the_file_it_links():
    lines = headline_lines()
    assert len(lines) >= 5
    for line in lines:
        links = re.findall(r"\]\((benchmarks/results/[^)]+)\)", line)
        values = [float(v) for p in links for v in numbers((REPO / p).read_text())]
        values += [
            float(v) for p in links for v in re.findall(r"(?<![\w.])-?\d+(?![\w.])", (REPO / p).read_text())
        ]
        missing = [n for n in numbers(re.sub(r"\]\([^)]*\)", "]", line)) if not matches(n, values)]
        assert not missing, f"README headline: {missing} not in {links}: {line[:120]}..."


def test_the_headline_check_sees_a_wrong_number():
    assert matches("0.30", [0.3012]) and not matches("0.30", [0.31]) and matches("6.57e-05", [6.5714e-05])


# --- the Layout tree ---------------------------------------------------------------------------------------------
def layout() -> list[tuple[str, str]]:
    """(path, description) of every entry of the README's Layout tree; a line indented past the names (to the
    descriptions' column) continues the entry above."""
    m = re.search(r"^## Layout\n.*?```text\n(.*?)```", README, re.S | re.M)
    assert m, "README has no Layout tree"
    out, stack = [], []
    for line in m.group(1).splitlines():
        indent = len(line) - len(line.lstrip())
        if indent >= 20:
            out[-1] = (out[-1][0], f"{out[-1][1]}  {line.strip()}")
            continue
        name, _, desc = line.strip().partition(" ")
        stack = stack[: indent // 2] + [name]
        out.append(("".join(stack), desc.strip()))
    return out


def test_the_layout_lists_every_module_of_the_package_in_layer_order():
    tree = layout()
    files = {p for p, _ in tree if p.endswith(".py")}
    package = {
        str(p.relative_to(REPO))
        for p in (REPO / "pose6daug").rglob("*.py")
        if not (p.name == "__init__.py" and p.parent != REPO / "pose6daug")  # the subpackages' markers
    }
    assert files == package, (
        f"not in the tree: {sorted(package - files)}; not in the package: {sorted(files - package)}"
    )
    stages = [p.split("/")[1] for p, _ in tree if p.count("/") == 2 and p.endswith("/")]
    assert stages == LAYERS


def test_the_layout_names_the_rule_that_runs_each_module():
    tagged = {}
    for path, desc in layout():
        if m := re.search(r"\s{2,}(?:rules?|checkpoint) ([\w, ]+)$", desc):
            module = path.removesuffix(".py").replace("/", ".").removesuffix(".__main__")
            for rule in m.group(1).split(", "):
                tagged[rule] = module
    runs = {}
    for rule, d in workflow_rules().items():
        if d["shell"] and (m := re.search(r"python -m (pose6daug[\w.]*)", d["shell"])):
            runs[rule] = m.group(1)
    assert tagged == runs
