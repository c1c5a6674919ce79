#!/usr/bin/env bash
# The Ceres smoother on every shipped pose graph (data/posegraph/*.g2o.gz),
# both objectives, chordal initialization, one thread. Each run is repeated
# REPEATS times and the median solve time kept. Writes
# tools/bench/results/posegraph.{json,md} with our cost and time next to
# SE-Sync's f* and time and g2o's chi2 and time.
#   tools/bench/bench_posegraph.sh [BUILD_DIR] [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}; repeats=${2:-3}
bin="$build/bin/sightline"
results=tools/bench/results; mkdir -p "$results"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
files=(sesync_intel sesync_manhattan sesync_CSAIL sphere2500 input_INTEL_g2o input_M3500_g2o input_MITb_g2o smallGrid3D)
for f in "${files[@]}"; do
  for cost in sesync mahalanobis; do
    for r in $(seq 1 "$repeats"); do
      "$bin" posegraph --g2o "data/posegraph/$f.g2o.gz" --init chordal --cost "$cost" --threads 1 \
        > "$tmp/$f.$cost.$r.json"
    done
    echo "$f $cost: $(/usr/bin/python3 -c "import json;j=json.load(open('$tmp/$f.$cost.1.json'));print('%.6g in %d iterations, %.3f s'%(j['final_cost'],j['iterations'],j['solve_time_s']))")"
  done
done
/usr/bin/python3 - "$results" "$tmp" "$repeats" "$build" "${files[@]}" <<'PY'
import json, os, statistics, subprocess, sys
results, tmp, repeats, build, files = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5:]
lscpu = subprocess.run(['lscpu'], capture_output=True, text=True).stdout
field = lambda k: next((l.split(':', 1)[1].strip() for l in lscpu.splitlines() if l.startswith(k + ':')), '?')
machine = {"cpu": field('Model name'), "cpus": field('CPU(s)'), "threads_per_core": field('Thread(s) per core'),
           "load_average_at_end": os.getloadavg()}
commit = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True, text=True).stdout.strip()
# SE-Sync: f* (Rosen et al. 2019, Table 1; more digits: the team's reproduction in
# data/posegraph/SOURCES.md) and the time of SE-Sync built from source on a 2-core machine
# like this one, single-threaded (issue #5; the paper's laptop times in parentheses).
sesync = {"sesync_intel": (52.348, 0.13, 0.071), "sesync_manhattan": (6431.39, 0.28, 0.080),
          "sesync_CSAIL": (31.7037, 0.055, 0.010), "sphere2500": (1687.01, 1.3, 0.580),
          "input_INTEL_g2o": (393.653, None, None), "input_M3500_g2o": (193.862, None, None),
          "input_MITb_g2o": (61.154, None, None), "smallGrid3D": (1025.40, None, None)}
# g2o Gauss-Newton + CHOLMOD on the same machine (issue #5), else the team's numpy chi2*
# (SOURCES.md: g2o 2D error; 3D there uses the angle-axis error, not g2o's, so no 3D reference).
g2o = {"input_M3500_g2o": (137.913, 0.10, "g2o GN"), "sesync_intel": (45.005, 0.026, "g2o GN"),
       "sesync_manhattan": (3549.04, None, "numpy LM"), "sesync_CSAIL": (40.555, None, "numpy LM"),
       "input_INTEL_g2o": (215.830, None, "numpy LM"), "input_MITb_g2o": (41.163, None, "numpy LM")}
out = {"machine": machine, "commit": commit,
       "command": "tools/bench/bench_posegraph.sh %s %d" % (build, repeats),
       "per_run": "sightline posegraph --g2o data/posegraph/FILE.g2o.gz --init chordal --cost COST --threads 1",
       "runs": []}
md = ["# Pose-graph benchmarks: Ceres smoother vs SE-Sync and g2o", "",
      "Machine: %s, %s CPUs (%s threads per core), load average at the end %.1f / %.1f / %.1f "
      "(the machine is shared; times are the median of %d runs). Commit %s." % (
          machine["cpu"], machine["cpus"], machine["threads_per_core"], *machine["load_average_at_end"], repeats, commit),
      "Command: `%s`; each run: `%s`." % (out["command"], out["per_run"]),
      "Costs are full sums of squares (no 1/2). Solve time = `ceres::Solve` wall time (Ceres preprocessing "
      "included, problem construction and chordal initialization excluded; init time listed separately).", "",
      "## SE-Sync objective (`--cost sesync`)", "",
      "| file | V | E | ours f | SE-Sync f* | rel. diff | iterations | init [s] | solve [s] | SE-Sync time [s] (paper laptop) |",
      "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
rows_m = ["", "## Mahalanobis objective (`--cost mahalanobis`, g2o error, r = U e)", "",
          "| file | V | E | ours chi2 | reference chi2 | by | iterations | init [s] | solve [s] | g2o time [s] |",
          "|---|---:|---:|---:|---:|---|---:|---:|---:|---:|"]
fmt = lambda v, p="%.3f": "–" if v is None else p % v
for f in files:
    for cost in ("sesync", "mahalanobis"):
        runs = [json.load(open(os.path.join(tmp, "%s.%s.%d.json" % (f, cost, r)))) for r in range(1, repeats + 1)]
        j = runs[0]
        solve = statistics.median(r["solve_time_s"] for r in runs)
        init = statistics.median(r["init_time_s"] for r in runs)
        row = {"file": f, "cost": cost, "vertices": j["vertices"], "edges": j["edges"], "dimension": j["dimension"],
               "initial_cost": j["initial_cost"], "final_cost": j["final_cost"], "iterations": j["iterations"],
               "termination": j["termination"], "solve_time_s_median": solve, "init_time_s_median": init,
               "solve_time_s_all": [r["solve_time_s"] for r in runs]}
        if cost == "sesync":
            fstar, t_ref, t_paper = sesync[f]
            rel = (j["final_cost"] - fstar) / fstar
            row.update({"reference": "SE-Sync", "reference_cost": fstar, "reference_time_s": t_ref,
                        "relative_difference": rel})
            md.append("| %s | %d | %d | %.6g | %.6g | %.1e | %d | %.3f | %.3f | %s (%s) |" % (
                f, j["vertices"], j["edges"], j["final_cost"], fstar, rel, j["iterations"], init, solve,
                fmt(t_ref), fmt(t_paper)))
        else:
            ref = g2o.get(f)
            row.update({"reference": ref[2] if ref else None, "reference_cost": ref[0] if ref else None,
                        "reference_time_s": ref[1] if ref else None})
            rows_m.append("| %s | %d | %d | %.6g | %s | %s | %d | %.3f | %.3f | %s |" % (
                f, j["vertices"], j["edges"], j["final_cost"], fmt(ref[0] if ref else None, "%.6g"),
                ref[2] if ref else "–", j["iterations"], init, solve, fmt(ref[1] if ref else None)))
        out["runs"].append(row)
md += rows_m
# Targets of issue #5: f* to 1e-4 relative and time <= SE-Sync's; chi2 <= g2o's and time <= 1.5x g2o's.
verdict = ["", "## Targets (issue #5)", ""]
for r in out["runs"]:
    if r["reference_time_s"] is None:
        continue
    if r["cost"] == "sesync":
        cost_ok = abs(r["relative_difference"]) <= 1e-4
        time_ok = r["solve_time_s_median"] <= r["reference_time_s"]
        goal = "f within 1e-4 of f* and solve time <= %.3f s" % r["reference_time_s"]
    else:
        cost_ok = r["final_cost"] <= r["reference_cost"]
        time_ok = r["solve_time_s_median"] <= 1.5 * r["reference_time_s"]
        goal = "chi2 <= %.6g and solve time <= %.3f s" % (r["reference_cost"], 1.5 * r["reference_time_s"])
    r["target_met"] = {"cost": cost_ok, "time": time_ok}
    verdict.append("- %s, %s: %s: cost %s, time %s (%.3f s)" % (
        r["file"], r["cost"], goal, "met" if cost_ok else "MISSED", "met" if time_ok else "MISSED",
        r["solve_time_s_median"]))
md += verdict
md += ["", "3D Mahalanobis uses g2o's own error (rotation = vector part of the error quaternion), "
       "whose rotation chi2 is about 1/4 of the angle-axis chi2 in SOURCES.md, so no reference is listed for it."]
json.dump(out, open(os.path.join(results, "posegraph.json"), "w"), indent=2)
open(os.path.join(results, "posegraph.md"), "w").write("\n".join(md) + "\n")
print("\n".join(md))
PY
