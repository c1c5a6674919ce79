#!/usr/bin/env bash
# The main job on the shipped default world (called by `make demo` after the
# build): simulate a survey drive through the hospital past its camera network,
# write the run log with its ground truth, validate what was written, and map
# the run with the RBPF.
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
echo "== RBPF SLAM on the run (30 particles) =="
"$bin" slam --log "$out/hospital_run.log" --particles 30 --seed 1 --out "$out/slam" \
  > "$out/slam_summary.json"
/usr/bin/env python3 -c "import json; s=json.load(open('$out/slam_summary.json')); print('%d scans, %d updates, %.1f s, %.0f MiB peak' % (s['scans'], s['processed_scans'], s['filter_time_s'], s['peak_memory_mib']))"
echo
echo "Results in $out/:"
echo "  hospital_run.log               run log (CARMEN + Sightline detections), replayable"
echo "  hospital_run.truth.tum         true trajectory (TUM; e.g. evo_traj tum ...)"
echo "  hospital_run.odom.tum          odometry trajectory (TUM)"
echo "  hospital_run.cameras_true.yaml true camera poses and intrinsics"
echo "  simulate_summary.json          detections per camera, distance, message counts"
echo "  slam/map.pgm, map.yaml         the RBPF's map (best particle, map_server format)"
echo "  slam/trajectory.tum            its trajectory (compare with hospital_run.truth.tum)"
echo "  slam/entropy.csv               map / trajectory entropy per update (Stachniss 2005 Eq. 11-13)"
