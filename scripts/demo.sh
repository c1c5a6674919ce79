#!/usr/bin/env bash
# The main job on the shipped default world (called by `make demo` after the
# build): simulate a survey drive through the hospital past its camera network
# and write the run log with its ground truth, then validate what was written.
set -euo pipefail
build=${1:-build}
bin="$build/bin/sightline"
world=data/worlds/hospital/world.yaml
out=out/demo
mkdir -p "$out"

echo "== sightline demo: hospital world, seed 1 =="
"$bin" world info "$world" > "$out/world_info.json"
"$bin" simulate --world "$world" --path data/worlds/hospital/demo_path.txt --seed 1 \
  --out "$out/hospital_run.log" | tee "$out/simulate_summary.json"
"$bin" check "$out/hospital_run.log" "$out/hospital_run.truth.tum" \
  "$out/hospital_run.cameras_true.yaml" > "$out/check.json"
echo
echo "Results in $out/:"
echo "  hospital_run.log               run log (CARMEN + Sightline detections), replayable"
echo "  hospital_run.truth.tum         true trajectory (TUM; e.g. evo_traj tum ...)"
echo "  hospital_run.odom.tum          odometry trajectory (TUM)"
echo "  hospital_run.cameras_true.yaml true camera poses and intrinsics"
echo "  simulate_summary.json          detections per camera, distance, message counts"
