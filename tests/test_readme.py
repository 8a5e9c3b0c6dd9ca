"""The README against the code: the presets' numbers against the validated configs, every file, module and command
line it names against the repository, and its "Layout" tree against the package and the rules."""

from __future__ import annotations

import ast
import math
import re
from pathlib import Path


from pose6daug.objects.library import library_specs
from pose6daug.plan import jobs
from pose6daug.plan.config import load_schema, workflow_config
from tests.conftest import REPO
from tests.test_layout import LAYERS
from tests.test_rules import all_rules, shell_text

README = (REPO / "README.md").read_text()
PRESETS = REPO / "workflow" / "presets"


def section(title: str) -> str:
    """The text under a ``#``-heading, up to the next heading of any level, whitespace collapsed."""
    m = re.search(rf"^#+ {re.escape(title)}\n(.*?)(?=^#)", README, re.S | re.M)
    assert m, f"README has no section {title!r}"
    return " ".join(m.group(1).split())


def number(text: str, pattern: str) -> int | tuple[int, ...]:
    """The number(s) of the one phrase ``pattern`` matches in ``text`` (a phrase that drifted fails, not skips)."""
    found = re.findall(pattern, text)
    assert len(found) == 1, f"{pattern!r}: {len(found)} matches in {text[:200]!r}..."
    return tuple(map(int, found[0])) if isinstance(found[0], tuple) else int(found[0])


def preset_texts() -> dict[str, str]:
    text = section("Presets")
    default, rest = text.split("`snakemake --config preset=test`", 1)
    default, bench = default.split("`--config preset=bench`", 1)
    test, paper = rest.split("`--config preset=paper`", 1)
    return {"default": default, "bench": bench, "test": test, "paper": paper}


def load(preset: str | None, tmp_path: Path) -> dict:
    return workflow_config(
        {} if preset is None else {"preset": preset}, REPO if preset is None else tmp_path, PRESETS
    )


POOL = r"a pool of (\d+) evaluation objects \((\d+) seen, (\d+) unseen ID, (\d+) OOD\)"


def pool_counts(cfg: dict) -> tuple[int, int, int, int]:
    """The evaluation pool's size, and its objects seen by the base policy, unseen ID and OOD."""
    pool = jobs.eval_objects(cfg)
    seen = set(jobs.policy_seen_objects(cfg, cfg["evaluation"]["base_policy"]))
    split = {o: library_specs(cfg["objects"])[o]["split"] for o in pool}
    unseen_id = [o for o in pool if o not in seen and split[o] == "id"]
    return len(pool), len(seen & set(pool)), len(unseen_id), len([o for o in pool if split[o] == "ood"])


def test_the_default_preset_is_described_as_configured(tmp_path):
    cfg, text = load(None, tmp_path), preset_texts()["default"]
    geo, ev, tr = cfg["scene"]["geometry"], cfg["evaluation"], cfg["training"]
    assert number(text, r"(\d+) source episodes in") == len(cfg["episodes"])
    assert number(text, r"\((\d+) x (\d+) cm") == tuple(
        round(100 * (r[1] - r[0])) for r in (geo["region_x"], geo["region_y"])
    )
    assert number(text, r"\+-(\d+) degrees of yaw") == round(math.degrees(max(map(abs, geo["yaw_range"]))))
    assert number(text, r"(\d+) static swap targets?") == len(cfg["swap"]["targets"])
    assert number(text, r"(\d+) swap seeds?") == len(cfg["swap"]["seeds"])
    assert number(text, r"(\d+) MimicGen-style attempts? per pair") == cfg["baselines"]["mimicgen"]["attempts"]
    assert number(text, POOL) == pool_counts(cfg)
    assert number(text, r"(\d+) source episodes? per hard object") == cfg["failure_driven"]["per_object"]
    trained = [p for p, spec in tr["policies"].items() if spec.get("kind") != "expert"]
    assert number(text, r"(\d+) small policies") == len(trained)
    assert ("beside the scripted expert" in text) == (len(trained) < len(tr["policies"]))
    assert number(text, r"(\d+) steps each") == tr["params"]["steps"]
    assert number(text, r"(\d+) training seeds?") == len(tr["seeds"])
    assert number(text, r"(\d+) rollouts per policy, training seed and object") == ev["params"]["n"] * len(
        ev["seeds"]
    )


def test_the_bench_preset_is_described_as_configured(tmp_path):
    cfg, text = load("bench", tmp_path), preset_texts()["bench"]
    ev, tr = cfg["evaluation"], cfg["training"]
    assert number(text, r"(\d+) source episodes,") == len(cfg["episodes"])
    assert number(text, POOL) == pool_counts(cfg)
    assert number(text, r"(\d+) augmented episodes per method and hard pair") == len(
        cfg["failure_driven"]["seeds"]
    )
    assert number(text, r"(\d+) MimicGen-style attempts per pair") == cfg["baselines"]["mimicgen"]["attempts"]
    assert number(text, r"(\d+) training seeds") == len(tr["seeds"])
    assert number(text, r"(\d+) rollouts per policy, training seed and object") == ev["params"]["n"] * len(
        ev["seeds"]
    )


def test_the_test_and_paper_presets_are_described_as_configured(tmp_path):
    texts = preset_texts()
    cfg = load("test", tmp_path)
    assert number(texts["test"], r"on (\d+) library objects and (\d+) episodes?") == (
        len(library_specs(cfg["objects"])),
        len(cfg["episodes"]),
    )
    cfg, text, ev = load("paper", tmp_path), texts["paper"], None
    ev = cfg["evaluation"]
    assert (
        number(text, r"(\d+) augmented episodes per pair")
        == len(cfg["failure_driven"]["seeds"])
        == len(cfg["swap"]["seeds"])
    )
    assert number(text, r"(\d+) MimicGen-style attempts per pair") == cfg["baselines"]["mimicgen"]["attempts"]
    assert ("quality on every frame" in text) == (cfg["quality"]["frame_stride"] == 1)
    assert number(text, r"(\d+) training seeds") == len(cfg["training"]["seeds"])
    per_object = ev["params"]["n"] * len(ev["seeds"])
    assert number(text, r"(\d+) rollouts per policy and seed") == per_object * len(jobs.eval_objects(cfg))
    assert number(text, r"(\d+) per object") == per_object


def test_the_other_numbers_that_come_from_config(tmp_path):
    cfg, paper = load(None, tmp_path), load("paper", tmp_path)
    text = " ".join(README.split())
    attempts = load_schema()["properties"]["baselines"]["properties"]["mimicgen"]["properties"]["attempts"][
        "default"
    ]
    assert number(text, r"the paper's budget, (\d+), is the schema default") == attempts
    assert paper["baselines"]["mimicgen"]["attempts"] == attempts
    assert (
        number(text, r"`config.yaml` asks for (\d+) to keep the default run")
        == cfg["baselines"]["mimicgen"]["attempts"]
    )
    assert number(text, r"The default library has (\d+) instances") == len(library_specs(cfg["objects"]))
    render = cfg["render"]
    assert number(text, r"(\d+)x(\d+) at (\d+) Hz by default") == (
        render["width"],
        render["height"],
        cfg["scene"]["fps"],
    )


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


def test_every_module_and_name_the_readme_names_exists():
    names = sorted(set(re.findall(r"\bpose6daug(?:\.[A-Za-z_]\w*)+", README)))
    assert len(names) > 5
    wrong = []
    for name in names:
        parts = name.split(".")
        k = max(i for i in range(1, len(parts) + 1) if module_file(".".join(parts[:i])))
        rest = parts[k:]
        if rest and rest[0] not in defined_names(module_file(".".join(parts[:k]))):
            wrong.append(name)
    assert not wrong, f"README names modules or names that do not exist: {wrong}"


def test_every_file_and_command_line_the_readme_names_exists():
    paths = set(re.findall(r"\b((?:pose6daug|benchmarks|scripts|tests|workflow|rules|envs)/[\w./-]*\w)", README))
    paths = {
        p for p in paths if not p.startswith("pose6daug/") or p.endswith(".py")
    }  # repo ids like pose6daug/swap
    missing = sorted(p for p in paths if not (REPO / p).exists())
    assert not missing, f"README names files that do not exist: {missing}"
    for module in set(re.findall(r"python -m (pose6daug(?:\.\w+)+)", README)):
        f = module_file(module)
        assert f and (f.name != "__init__.py" or (f.parent / "__main__.py").is_file()), module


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
        if not (p.name == "__init__.py" and p.parent != REPO / "pose6daug")  # the subpackages' empty markers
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
    for rule, (_, d) in all_rules().items():
        if "shell" in d and (m := re.search(r"python -m (pose6daug[\w.]*)", shell_text(d["shell"]))):
            runs[rule] = m.group(1)
    assert tagged == runs
