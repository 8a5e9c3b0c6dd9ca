#!/usr/bin/env bash
# A bench preset, measured: run (or resume) `snakemake --config preset=<preset>` in its own working directory, then
# copy its report to benchmarks/results/<preset>/ with run.json (command, commit, machine, wall and CPU time of the
# preset's own jobs).
#   scripts/run_bench.sh [preset (default: bench)] [workdir (default: <preset>_run)] [cores (default: 2)]
# Interrupted? Run the same command again: finished jobs are kept, each invocation's wall time is added up.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
preset=${1:-bench}
workdir=$(mkdir -p "${2:-${preset}_run}" && cd "${2:-${preset}_run}" && pwd)
cores=${3:-2}
out="$repo/benchmarks/results/$preset"
cmd=(snakemake -s "$repo/Snakefile" --directory "$workdir" --cores "$cores" --config "preset=$preset" --rerun-incomplete)
# the tree the run starts from (the outcome copied below modifies tracked files, so it is measured now)
commit=$(git -C "$repo" rev-parse HEAD)
dirty=$([ -n "$(git -C "$repo" status --porcelain --untracked-files=no)" ] && echo true || echo false)
start=$(date +%s.%N)
"${cmd[@]}" 2>&1 | tee -a "$workdir/bench.log"
end=$(date +%s.%N)
echo "$start $end $commit $dirty" >> "$workdir/invocations.txt"
[ "$(git -C "$repo" rev-parse HEAD)" = "$commit" ] || { echo "error: $repo moved from $commit during the run" >&2; exit 1; }
mkdir -p "$out"
cp "$workdir"/results/report/*.csv "$workdir"/results/report/*.md "$workdir"/results/report/*.png "$out"/
[ -f "$workdir/results/hard/targets.json" ] && cp "$workdir/results/hard/targets.json" "$out"/
# the preset's own jobs (a working directory seeded from another preset's holds that preset's jobs too)
"${cmd[@]}" -n --forceall | sed -n 's/^ *benchmark: //p' | sort -u > "$workdir/dag_benchmarks.txt"
python - "$workdir" "$out" "${cmd[*]}" <<'PY'
import json, platform, sys
from pathlib import Path
import pandas as pd

workdir, out, cmd = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
# one line per invocation: start, end, and (from this script's later versions) the commit and whether it was dirty
lines = [line.split() for line in (workdir / "invocations.txt").read_text().splitlines()]
spans = [(float(f[0]), float(f[1])) for f in lines]
dag = [workdir / line for line in (workdir / "dag_benchmarks.txt").read_text().split()]
done = [p for p in dag if p.exists()]
bench = [pd.read_csv(p, sep="\t") for p in done]
jobs = pd.concat(bench, ignore_index=True) if bench else pd.DataFrame({"cpu_time": [], "s": []})
by_rule = {}
for p in done:
    rule = p.relative_to(workdir / "results" / "benchmarks").parts[0].removesuffix(".tsv")
    t = pd.read_csv(p, sep="\t")
    r = by_rule.setdefault(rule, {"jobs": 0, "cpu_seconds": 0.0, "wall_seconds": 0.0})
    r["jobs"] += 1
    r["cpu_seconds"] += float(t["cpu_time"].sum())
    r["wall_seconds"] += float(t["s"].sum())
cpu = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
model = next((line.split(":", 1)[1].strip() for line in cpu.splitlines() if line.startswith("model name")), "")
record = {
    "command": cmd,
    "commit": lines[-1][2],
    "dirty": lines[-1][3] == "true",
    "invocation_commits": [{"commit": f[2], "dirty": f[3] == "true"} if len(f) > 2 else None for f in lines],
    "machine": {"cpu": model, "cores": len([l for l in cpu.splitlines() if l.startswith("processor")]),
                "platform": platform.platform(), "python": platform.python_version()},
    "invocations": len(spans),
    "wall_seconds": sum(e - s for s, e in spans),
    "jobs": len(jobs),
    "jobs_in_dag": len(dag),
    "jobs_outside_dag": sum(1 for _ in (workdir / "results" / "benchmarks").rglob("*.tsv")) - len(done),
    "cpu_seconds_jobs": float(jobs["cpu_time"].sum()),
    "by_rule": dict(sorted(by_rule.items())),
}
(out / "run.json").write_text(json.dumps(record, indent=1) + "\n")
print(json.dumps({k: v for k, v in record.items() if k != "by_rule"}, indent=1))
PY
