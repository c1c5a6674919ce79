#!/usr/bin/env bash
# RBPF accuracy, speed and memory on the real MIT CSAIL log: seeds x particle
# counts, each scored with the Kümmerle et al. 2009 relations. Writes
# tools/bench/results/slam_csail.{json,md}.
#   tools/bench/slam_csail.sh [BUILD_DIR] [SEEDS] [PARTICLE_COUNTS...]
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}; seeds=${2:-10}; shift 2 || true
counts=("$@"); [ ${#counts[@]} -eq 0 ] && counts=(15 30 60)
bin="$build/bin/sightline"
results=tools/bench/results; mkdir -p "$results"
name=${SLAM_BENCH_NAME:-slam_csail}  # output file name (without extension)
tmp=$(mktemp -d)
rows=()
for n in "${counts[@]}"; do
  for s in $(seq 1 "$seeds"); do
    out="$tmp/n${n}_s${s}"
    "$bin" slam --log data/slam/mit-csail.clf.gz --particles "$n" --seed "$s" --out "$out" > "$out.summary.json"
    "$bin" eval relations --trajectory "$out/trajectory.tum" --relations data/slam/mit-csail.relations \
      > "$out.eval.json" 2> /dev/null
    rows+=("$n $s $out")
    echo "particles $n seed $s: $(/usr/bin/python3 -c "import json;e=json.load(open('$out.eval.json'));s=json.load(open('$out.summary.json'));print('%.4f m, %.2f deg, %.1f s, %.0f MiB'%(e['trans_m']['mean'],e['rot_deg']['mean'],s['filter_time_s'],s['peak_memory_mib']))")"
  done
done
/usr/bin/python3 - "$results" "$tmp" "${counts[*]}" "$seeds" "$name" <<'PY'
import json, sys, os, statistics, subprocess, platform
results, tmp, counts, seeds, name = sys.argv[1], sys.argv[2], sys.argv[3].split(), int(sys.argv[4]), sys.argv[5]
cpu = next((l.split(':')[1].strip() for l in open('/proc/cpuinfo') if l.startswith('model name')), '?')
commit = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True, text=True).stdout.strip()
out = {"machine": {"cores": os.cpu_count(), "cpu": cpu}, "commit": commit,
       "command": "tools/bench/slam_csail.sh build %d %s" % (seeds, " ".join(counts)), "runs": []}
md = ["# RBPF on the MIT CSAIL log (1988 scans, 424 s)", "",
      "Machine: %d cores, %s; commit %s." % (os.cpu_count(), cpu, commit),
      "Command: `%s`. Metric: Kümmerle et al. 2009 relations (1172), metricEvaluator conventions." % out["command"], "",
      "| particles | seed | trans. error [m] mean ± std | max [m] | rot. error [deg] mean | filter time [s] | scans/s | peak memory [MiB] | resamplings |",
      "|---|---|---|---|---|---|---|---|---|"]
for n in counts:
    trans = []
    for s in range(1, seeds + 1):
        base = os.path.join(tmp, "n%s_s%d" % (n, s))
        e = json.load(open(base + ".eval.json")); m = json.load(open(base + ".summary.json"))
        r = {"particles": int(n), "seed": s, "trans_m": e["trans_m"], "rot_deg": e["rot_deg"],
             "filter_time_s": m["filter_time_s"], "scans_per_second": m["scans_per_second"],
             "peak_memory_mib": m["peak_memory_mib"], "resamplings": m["resamplings"],
             "processed_scans": m["processed_scans"]}
        out["runs"].append(r); trans.append(e["trans_m"]["mean"])
        md.append("| %s | %d | %.4f ± %.4f | %.3f | %.2f | %.1f | %.0f | %.0f | %d |" % (
            n, s, e["trans_m"]["mean"], e["trans_m"]["std"], e["trans_m"]["max"], e["rot_deg"]["mean"],
            m["filter_time_s"], m["scans_per_second"], m["peak_memory_mib"], m["resamplings"]))
    md.append("| **%s** | all | mean %.4f, worst %.4f | | | | | | |" % (n, statistics.mean(trans), max(trans)))
md += ["", "References: GMapping 0.049 ± 0.049 m (Kümmerle et al. 2009); raw odometry 1.681 m."]
json.dump(out, open(os.path.join(results, name + ".json"), "w"), indent=2)
open(os.path.join(results, name + ".md"), "w").write("\n".join(md) + "\n")
print("\n".join(md))
PY
rm -rf "$tmp"
