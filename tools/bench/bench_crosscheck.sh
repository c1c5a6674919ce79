#!/usr/bin/env bash
# The cross-check of the camera-network EKF, the run-log smoother and the
# RBPF on the hospital demo drive (data/worlds/hospital/demo_path.txt):
#   1. seed 1 with the laser: `sightline slam` (30 particles), then
#      `sightline crosscheck` on the wheel odometry against the RBPF's
#      trajectory; with the RBPF trajectory as the motion input of both
#      estimators (--motion trajectory); and on the same log with its
#      odometry made 5 % long (a wrong wheel radius);
#   2. seeds 1..SEEDS without the laser, wheel odometry, against the true
#      trajectory: EKF vs smoother camera errors over several runs.
# Writes tools/bench/results/crosscheck.{json,md}.
#   tools/bench/bench_crosscheck.sh [BUILD_DIR] [SEEDS]
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}; seeds=${2:-6}
bin="$build/bin/sightline"
results=tools/bench/results; mkdir -p "$results"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
world=data/worlds/hospital/world.yaml
path=data/worlds/hospital/demo_path.txt
rbpf_alphas="1e-3 1e-5 1e-2 1e-4"

"$bin" simulate --world "$world" --path "$path" --seed 1 --out "$tmp/run.log" > "$tmp/simulate.json"
"$bin" slam --log "$tmp/run.log" --particles 30 --seed 1 --threads 1 --out "$tmp/slam" > "$tmp/slam.json"
echo "slam: $(python3 -c "import json;print(json.load(open('$tmp/slam.json'))['wall_time_s'])") s"
"$bin" crosscheck --log "$tmp/run.log" --out "$tmp/odometry" --trajectory "$tmp/slam/trajectory.tum" \
  | tee "$tmp/odometry.txt"
"$bin" crosscheck --log "$tmp/run.log" --out "$tmp/motion" --trajectory "$tmp/slam/trajectory.tum" \
  --motion trajectory --trajectory-alphas $rbpf_alphas | tee "$tmp/motion.txt"
# The odometry 5 % long: every ODOM increment's translation scaled, re-integrated.
python3 - "$tmp/run.log" "$tmp/biased.log" 1.05 <<'PY'
import math, sys
src, dst, scale = sys.argv[1], sys.argv[2], float(sys.argv[3])
prev = cur = None
with open(dst, "w") as out:
    for line in open(src):
        if line.startswith("ODOM "):
            f = line.split()
            x, y, h = float(f[1]), float(f[2]), float(f[3])
            if prev is None:
                cur = (x, y, h)
            else:
                px, py, ph = prev
                lx = math.cos(ph) * (x - px) + math.sin(ph) * (y - py)
                ly = -math.sin(ph) * (x - px) + math.cos(ph) * (y - py)
                cx, cy, ch = cur
                cur = (cx + scale * (math.cos(ch) * lx - math.sin(ch) * ly),
                       cy + scale * (math.sin(ch) * lx + math.cos(ch) * ly),
                       math.remainder(ch + (h - ph), 2 * math.pi))
            prev = (x, y, h)
            f[1:4] = [repr(v) for v in cur]
            line = " ".join(f) + "\n"
        out.write(line)
PY
"$bin" crosscheck --log "$tmp/biased.log" --out "$tmp/biased" --trajectory "$tmp/slam/trajectory.tum" \
  | tee "$tmp/biased.txt"
for s in $(seq 1 "$seeds"); do
  "$bin" simulate --world "$world" --path "$path" --seed "$s" --no-laser --out "$tmp/s$s.log" > /dev/null
  "$bin" crosscheck --log "$tmp/s$s.log" --out "$tmp/s$s" --trajectory "$tmp/s$s.truth.tum" \
    | grep -E "^smoother|camera errors"
done

python3 - "$results" "$tmp" "$seeds" "$build" "$rbpf_alphas" <<'PY'
import json, os, statistics, subprocess, sys
results, tmp, seeds, build, rbpf_alphas = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5]
lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
field = lambda k: next((l.split(":", 1)[1].strip() for l in lscpu.splitlines() if l.startswith(k + ":")), "?")
machine = {"cpu": field("Model name"), "cpus": field("CPU(s)"), "load_average_at_end": os.getloadavg()}
commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
dirty = bool(subprocess.run(["git", "status", "--porcelain", "--", "estimation/smoother", "tools/sightline"],
                            capture_output=True, text=True).stdout.strip())
load = lambda name: json.load(open(os.path.join(tmp, name, "crosscheck.json")))
slam = json.load(open(os.path.join(tmp, "slam.json")))

def row(name, j):
    e = j["errors_vs_truth"]
    c, k, sm = e["cameras"], e["keyframes"], j["smoother"]
    t = j["trajectory"] or {}
    return {"run": name,
            "ekf_median_m": c["ekf"]["position_m"]["median"], "ekf_max_m": c["ekf"]["position_m"]["max"],
            "smoother_median_m": c["smoother"]["position_m"]["median"],
            "smoother_max_m": c["smoother"]["position_m"]["max"],
            "ekf_rotation_median_deg": c["ekf"]["rotation_deg"]["median"],
            "smoother_rotation_median_deg": c["smoother"]["rotation_deg"]["median"],
            "ekf_s": j["ekf"]["runtime_s"], "smoother_build_s": sm["build_time_s"],
            "smoother_solve_s": sm["solve_time_s"], "smoother_covariance_s": sm["covariance_time_s"],
            "iterations": sm["iterations"], "termination": sm["termination"], "cost_per_dof": sm["cost_per_dof"],
            "keyframes": sm["keyframes"], "corners": sm["corner_factors"],
            "cameras_flagged": j["cameras_flagged"], "poses_flagged": t.get("poses_flagged"),
            "poses_with_marginals": t.get("with_covariance"),
            "trajectory_vs_smoother_mean_m": t.get("translation_mean_m"),
            "trajectory_vs_smoother_max_m": t.get("translation_max_m"),
            "smoother_keyframes_vs_truth_mean_m": k["smoother"]["translation_m"]["mean"],
            "trajectory_vs_truth_mean_m": k.get("trajectory", {}).get("translation_m", {}).get("mean"),
            "trajectory_vs_truth_max_m": k.get("trajectory", {}).get("translation_m", {}).get("max")}

demo = [row("seed 1, wheel odometry, vs RBPF trajectory", load("odometry")),
        row("seed 1, RBPF trajectory as the motion input (alphas %s)" % rbpf_alphas, load("motion")),
        row("seed 1, odometry 5 % long, vs RBPF trajectory", load("biased"))]
runs = [row("seed %d, wheel odometry, vs true trajectory" % s, load("s%d" % s)) for s in range(1, seeds + 1)]
pooled = {}
for who in ("ekf", "smoother"):
    errs = []
    for s in range(1, seeds + 1):
        for c in load("s%d" % s)["cameras"]:
            v = (c.get("truth") or {}).get(who + "_position_error_m")
            if v is not None: errs.append(v)
    pooled[who] = {"cameras": len(errs), "median_m": statistics.median(errs), "mean_m": statistics.mean(errs)}
out = {"machine": machine, "commit": commit, "working_tree_modified": dirty,
       "command": "tools/bench/bench_crosscheck.sh %s %d" % (build, seeds),
       "slam": {"particles": 30, "wall_time_s": slam["wall_time_s"]},
       "demo": demo, "seeds": runs, "pooled_camera_errors": pooled}
json.dump(out, open(os.path.join(results, "crosscheck.json"), "w"), indent=2)

f = lambda v, d=3: "-" if v is None else ("%.*f" % (d, v))
md = ["# Cross-check: camera-network EKF vs run-log smoother vs RBPF (hospital demo drive)", "",
      "Machine: %s, %s CPUs, load average at the end %.1f / %.1f / %.1f (shared machine). Commit %s%s." % (
          machine["cpu"], machine["cpus"], *machine["load_average_at_end"], commit,
          " + uncommitted changes" if dirty else ""),
      "Command: `%s`. RBPF: `sightline slam --particles 30 --seed 1 --threads 1`, %.1f s." % (
          out["command"], slam["wall_time_s"]), "",
      "Camera errors are position errors against the log's SL_TRUE_CAMERA poses. Times: EKF = the whole "
      "calibrate job (read, filter, write); smoother = problem build / ceres::Solve / ceres::Covariance. "
      "Flags: differences beyond 3 sigma (chi-square 0.9973: 20.06 for 6 dof cameras, 14.16 for 3 dof poses).", "",
      "## Demo drive (seed 1)", "",
      "| run | EKF median / max [m] | smoother median / max [m] | EKF [s] | smoother build / solve / cov [s] | iterations | cost/dof | cameras flagged | poses flagged | trajectory vs smoother mean / max [m] | RBPF vs truth mean / max [m] |",
      "|---|---|---|---:|---|---:|---:|---:|---|---|---|"]
for r in demo:
    md.append("| %s | %s / %s | %s / %s | %s | %s / %s / %s | %d | %s | %d | %s of %s | %s / %s | %s / %s |" % (
        r["run"], f(r["ekf_median_m"]), f(r["ekf_max_m"]), f(r["smoother_median_m"]), f(r["smoother_max_m"]),
        f(r["ekf_s"], 2), f(r["smoother_build_s"], 2), f(r["smoother_solve_s"], 2), f(r["smoother_covariance_s"], 2),
        r["iterations"], f(r["cost_per_dof"], 2), len(r["cameras_flagged"]), r["poses_flagged"],
        r["poses_with_marginals"], f(r["trajectory_vs_smoother_mean_m"]), f(r["trajectory_vs_smoother_max_m"]),
        f(r["trajectory_vs_truth_mean_m"]), f(r["trajectory_vs_truth_max_m"])))
md += ["", "## Wheel odometry over seeds (no laser; the true trajectory as --trajectory)", "",
       "| run | EKF median / max [m] | smoother median / max [m] | smoother solve [s] | iterations | cost/dof | cameras flagged | poses flagged |",
       "|---|---|---|---:|---:|---:|---:|---|"]
for r in runs:
    md.append("| %s | %s / %s | %s / %s | %s | %d | %s | %d | %s of %s |" % (
        r["run"], f(r["ekf_median_m"]), f(r["ekf_max_m"]), f(r["smoother_median_m"]), f(r["smoother_max_m"]),
        f(r["smoother_solve_s"], 2), r["iterations"], f(r["cost_per_dof"], 2), len(r["cameras_flagged"]),
        r["poses_flagged"], r["poses_with_marginals"]))
md += ["", "Pooled over the %d runs: EKF median %.3f m (mean %.3f), smoother median %.3f m (mean %.3f), %d cameras each." % (
    seeds, pooled["ekf"]["median_m"], pooled["ekf"]["mean_m"], pooled["smoother"]["median_m"],
    pooled["smoother"]["mean_m"], pooled["smoother"]["cameras"]), ""]
open(os.path.join(results, "crosscheck.md"), "w").write("\n".join(md))
print("\n".join(md))
PY
