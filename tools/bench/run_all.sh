#!/usr/bin/env bash
# Runs every benchmark binary and keeps its JSON output, plus a Markdown
# summary naming the machine and the exact command, in tools/bench/results/.
set -euo pipefail
build=${1:-build}
cd "$(dirname "$0")/../.."
results=tools/bench/results
mkdir -p "$results"
md="$results/README.md"
{
  echo "# Benchmark results"
  echo
  echo "Machine: $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
  echo "Date: $(date -u +%Y-%m-%dT%H:%MZ), commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo
} > "$md"
for b in "$build"/bin/bench_*; do
  name=$(basename "$b")
  cmd="$b --benchmark_format=json --benchmark_out=$results/$name.json --benchmark_repetitions=3 --benchmark_report_aggregates_only=true"
  echo "== $cmd"
  $cmd > /dev/null
  {
    echo "## $name"
    echo
    echo "Command: \`$cmd\`"
    echo
    echo '```'
    python3 - "$results/$name.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
for b in d["benchmarks"]:
    if b.get("aggregate_name", "mean") != "mean":
        continue
    extra = ", ".join(f"{k}={v:.4g}" for k, v in b.items()
                      if k not in ("name", "run_name", "run_type", "repetitions", "repetition_index",
                                   "threads", "iterations", "real_time", "cpu_time", "time_unit",
                                   "aggregate_name", "aggregate_unit", "family_index",
                                   "per_family_instance_index") and isinstance(v, (int, float)))
    print(f"{b['name']:<45} {b['real_time']:10.3f} {b['time_unit']}  {extra}")
PY
    echo '```'
    echo
  } >> "$md"
done
cat "$md"
# Pose-graph benchmarks against SE-Sync / g2o (tools/bench/results/posegraph.md).
tools/bench/bench_posegraph.sh "$build"
