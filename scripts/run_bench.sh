#!/usr/bin/env bash
# A bench preset, measured: run (or resume) `snakemake --config preset=<preset>` in its own working directory, then
# copy its report to benchmarks/results/<preset>/ with run.json (command, commit, machine, wall and CPU time).
#   scripts/run_bench.sh [preset (default: bench)] [workdir (default: <preset>_run)] [cores (default: 2)]
# Interrupted? Run the same command again: finished jobs are kept, each invocation's wall time is added up.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
preset=${1:-bench}
workdir=$(mkdir -p "${2:-${preset}_run}" && cd "${2:-${preset}_run}" && pwd)
cores=${3:-2}
out="$repo/benchmarks/results/$preset"
cmd=(snakemake -s "$repo/Snakefile" --directory "$workdir" --cores "$cores" --config "preset=$preset" --rerun-incomplete)
start=$(date +%s.%N)
"${cmd[@]}" 2>&1 | tee -a "$workdir/bench.log"
end=$(date +%s.%N)
echo "$start $end" >> "$workdir/invocations.txt"
mkdir -p "$out"
cp "$workdir"/results/report/*.csv "$workdir"/results/report/*.md "$workdir"/results/report/*.png "$out"/
[ -f "$workdir/results/hard/targets.json" ] && cp "$workdir/results/hard/targets.json" "$out"/
python - "$workdir" "$out" "$repo" "${cmd[*]}" <<'PY'
import json, platform, subprocess, sys
from pathlib import Path
import pandas as pd

workdir, out, repo, cmd = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3]), sys.argv[4]
spans = [tuple(map(float, line.split())) for line in (workdir / "invocations.txt").read_text().splitlines()]
bench = [pd.read_csv(p, sep="\t") for p in (workdir / "results" / "benchmarks").rglob("*.tsv")]
jobs = pd.concat(bench, ignore_index=True) if bench else pd.DataFrame({"cpu_time": [], "s": []})
by_rule = {}
for p in (workdir / "results" / "benchmarks").rglob("*.tsv"):
    rule = p.relative_to(workdir / "results" / "benchmarks").parts[0].removesuffix(".tsv")
    t = pd.read_csv(p, sep="\t")
    r = by_rule.setdefault(rule, {"jobs": 0, "cpu_seconds": 0.0, "wall_seconds": 0.0})
    r["jobs"] += 1
    r["cpu_seconds"] += float(t["cpu_time"].sum())
    r["wall_seconds"] += float(t["s"].sum())
git = lambda *a: subprocess.run(["git", "-C", str(repo), *a], capture_output=True, text=True).stdout.strip()
cpu = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
model = next((line.split(":", 1)[1].strip() for line in cpu.splitlines() if line.startswith("model name")), "")
record = {
    "command": cmd,
    "commit": git("rev-parse", "HEAD"),
    "dirty": bool(git("status", "--porcelain", "--untracked-files=no")),
    "machine": {"cpu": model, "cores": len([l for l in cpu.splitlines() if l.startswith("processor")]),
                "platform": platform.platform(), "python": platform.python_version()},
    "invocations": len(spans),
    "wall_seconds": sum(e - s for s, e in spans),
    "jobs": len(jobs),
    "cpu_seconds_jobs": float(jobs["cpu_time"].sum()),
    "by_rule": dict(sorted(by_rule.items())),
}
(out / "run.json").write_text(json.dumps(record, indent=1) + "\n")
print(json.dumps({k: v for k, v in record.items() if k != "by_rule"}, indent=1))
PY
