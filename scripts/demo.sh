#!/usr/bin/env bash
# The main job on built-in data: installs what is missing, builds, and runs
# `depthgrasp demo`: the synthetic pinch experiment through convert, track,
# evaluate and the grasp simulation, with figures. Results in out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
build/bin/depthgrasp demo --output out/demo --overwrite
