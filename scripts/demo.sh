#!/usr/bin/env bash
# The main job on built-in data: installs what is missing, builds, renders the
# pinch experiment with the synthetic Kinect v1 and converts it to calibrated
# point clouds.
# Results land in out/quickstart/ (replaced on every run).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
bin=build/bin/depthgrasp
out=out/quickstart
mkdir -p "$out"
"$bin" synth --scene pinch --seed 1 --output "$out/recording" --overwrite
"$bin" convert --input "$out/recording" --calibration "$out/recording/calibration.yaml" \
  --output "$out/clouds" --format pcd --organized --jobs 0 --overwrite
/usr/bin/python3 notebooks-export/convert_overview.py "$out/clouds" --output "$out/overview.png"
echo "quickstart: recording in $out/recording, point clouds in $out/clouds, figure $out/overview.png"
