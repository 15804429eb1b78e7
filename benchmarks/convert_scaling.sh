#!/usr/bin/env bash
# `depthgrasp convert` against the hand-written PCL loop a researcher would write
# instead (../shared/anchors/plain_pcl_convert.cc, built as build/benchmarks/plain_pcl_convert),
# side by side in one run: fakenect depth PGMs -> tangent model -> organised binary
# PCD. Alternates peer, --jobs 1 and --jobs 2 REPEATS times (default 5) and reports
# medians of wall time, CPU time and peak memory, with ratios; then PLY and EXR at
# --jobs 1, a synthetic recording of LONG frames (default 1000) for the cost per
# frame at scale; in both sets the I/O floor (io_floor.cc: reading the input
# files and writing the output's bytes, a file per frame, in one process)
# alternating with the others. Writes benchmarks/results/convert_scaling.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${BIN:-build/bin/depthgrasp}
peer=${PEER:-build/benchmarks/plain_pcl_convert}
rec=${REC:-../shared/datasets/fakenect-office-planes}
repeats=${REPEATS:-5}
long=${LONG:-1000}
calib=calibration/paper.yaml
for f in "$bin" "$peer" "${FLOOR:-build/benchmarks/io_floor}"; do [ -x "$f" ] || { echo "convert_scaling: $f is not built" >&2; exit 1; }; done
[ -d "$rec" ] || { echo "convert_scaling: $rec is absent" >&2; exit 1; }
tmp=${TMPDIR_BENCH:-$(mktemp -d -p "$(dirname "$(readlink -f "$bin")")")}  # the outputs' filesystem
trap 'rm -rf "$tmp"' EXIT

# One timed run: prints "wall_s cpu_s peak_kb". Wall time from the shell's
# microsecond clock around the run; CPU time (10 ms resolution) and peak
# resident memory from /usr/bin/time.
timed() {
  local t0=$EPOCHREALTIME
  /usr/bin/time -f '%U %S %M' -o "$tmp/time" "$@" >/dev/null 2>"$tmp/err" || { cat "$tmp/err" >&2; exit 1; }
  local t1=$EPOCHREALTIME
  awk -v a="$t0" -v b="$t1" '{ printf "%.4f %.3f %d\n", b - a, $1 + $2, $3 }' "$tmp/time"
}
median() { sort -g | awk '{ a[NR] = $1 } END { print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2 }'; }

# Runs name "command..." alternately, REPEATS times; leaves medians in $tmp/<name>.{wall,cpu,mem}.
declare -a names=() cmds=()
add() { names+=("$1"); cmds+=("$2"); }
run_set() {
  local input=$1 frames=$2
  for n in "${names[@]}"; do : >"$tmp/$n.runs"; done
  for _ in $(seq 1 "$repeats"); do
    for i in "${!names[@]}"; do
      # The previous run's files deleted and the deletion on disk before the
      # next run starts (this filesystem discards freed blocks at commit).
      rm -rf "$tmp/out"; mkdir -p "$tmp/out"; sync
      # shellcheck disable=SC2086
      timed ${cmds[$i]//@IN@/$input} >>"$tmp/${names[$i]}.runs"
      # On this VM the first process to write after the peer's memory-mapped
      # files are freed pays up to 5x for its page cache, whoever it is: an
      # untimed run of the floor's writer takes that after each peer run.
      if [ "${names[$i]}" = peer ]; then
        rm -rf "$tmp/out"; sync
        # shellcheck disable=SC2086
        ${floor_cmd//@IN@/$input} && rm -rf "$tmp/out" && sync
      fi
    done
  done
  for n in "${names[@]}"; do
    for k in 1 2 3; do awk -v k=$k '{ print $k }' "$tmp/$n.runs" | median >"$tmp/$n.$k"; done
    awk '{ print $1 }' "$tmp/$n.runs" | sort -g | head -1 >"$tmp/$n.min"  # the fastest run's wall time
  done
  printf '%-14s %9s %9s %9s %10s %12s\n' run wall_s cpu_s peak_MB ms/frame "peer/this"
  for n in "${names[@]}"; do
    printf '%-14s %9.4f %9.3f %9.1f %10.2f %12.2f\n' "$n" "$(cat $tmp/$n.1)" "$(cat $tmp/$n.2)" \
      "$(awk '{ print $1 / 1024 }' $tmp/$n.3)" "$(awk -v f=$frames '{ print 1000 * $1 / f }' $tmp/$n.1)" \
      "$(awk -v p="$(cat $tmp/peer.1)" '{ print p / $1 }' $tmp/$n.1)"
  done
}
json_set() {
  local label=$1 frames=$2 out=""
  for n in "${names[@]}"; do
    out+="${out:+, }{\"run\": \"$n\", \"wall_s\": $(cat $tmp/$n.1), \"cpu_s\": $(cat $tmp/$n.2), \"peak_kb\": $(cat $tmp/$n.3), \"peer_over_this_wall\": $(awk -v p="$(cat $tmp/peer.1)" '{ printf "%.3f", p / $1 }' $tmp/$n.1)}"
  done
  echo "{\"input\": \"$label\", \"frames\": $frames, \"runs\": [$out]}"
}

ours="$bin convert -i @IN@ -c $calib -o $tmp/out/c --format"
floor_cmd="${FLOOR:-build/benchmarks/io_floor} @IN@ $tmp/out/c $((640 * 480 * 12 + 173))"
add peer "$peer @IN@ $tmp/out"
add floor "$floor_cmd"
add jobs1 "$ours pcd --organized --jobs 1"
add jobs2 "$ours pcd --organized --jobs 2"
add ply_jobs1 "$ours ply --organized --jobs 1"
add exr_jobs1 "$ours exr --jobs 1"
add exr_zip_jobs1 "$ours exr --exr-compression zip --jobs 1"
frames=$(find "$rec" -name 'd-*.pgm' | wc -l)
echo "== $rec ($frames frames), medians of $repeats alternating runs"
run_set "$rec" "$frames"
sets=("$(json_set "$(basename "$rec")" "$frames")")
# Each output's time against PCD's, and each run's peak memory above the
# peer's in frames (a frame: the 640x480 XYZ image, 3.5 MiB).
ratio() { awk -v a="$(cat "$tmp/$1.1")" -v b="$(cat "$tmp/$2.1")" 'BEGIN { printf "%.2f", a / b }'; }
frames_over() { awk -v a="$(cat "$tmp/$1.3")" -v b="$(cat "$tmp/peer.3")" 'BEGIN { printf "%.2f", (a - b) / (640 * 480 * 12 / 1024) }'; }
printf 'time / PCD time (jobs 1): PLY %s, EXR %s, EXR ZIP %s\n' "$(ratio ply_jobs1 jobs1)" "$(ratio exr_jobs1 jobs1)" "$(ratio exr_zip_jobs1 jobs1)"
printf 'peak memory above the peer, in frames: jobs1 %s, jobs2 %s, PLY %s, EXR %s\n' "$(frames_over jobs1)" "$(frames_over jobs2)" "$(frames_over ply_jobs1)" "$(frames_over exr_jobs1)"
over_pcd="{\"ply\": $(ratio ply_jobs1 jobs1), \"exr\": $(ratio exr_jobs1 jobs1), \"exr_zip\": $(ratio exr_zip_jobs1 jobs1)}"
mem_frames="{\"jobs1\": $(frames_over jobs1), \"jobs2\": $(frames_over jobs2), \"ply_jobs1\": $(frames_over ply_jobs1), \"exr_jobs1\": $(frames_over exr_jobs1)}"

# The I/O floor ran alternating with the others (io_floor.cc: every input
# frame read, the same number of files of the organised PCD's size written, one
# process), taken as its fastest run (a floor; this VM's page-cache writes vary
# by up to 5x between runs): each run's median against it.
floor_ratio() { awk -v a="$(cat "$tmp/$1.1")" -v b="$(cat "$tmp/floor.min")" 'BEGIN { printf "%.2f", a / b }'; }
floor_line() {
  printf 'I/O floor (fastest run) %.3f s: jobs1 %sx and jobs2 %sx of it (their fastest: %.3f s, %.3f s)\n' \
    "$(cat $tmp/floor.min)" "$(floor_ratio jobs1)" "$(floor_ratio jobs2)" "$(cat $tmp/jobs1.min)" "$(cat $tmp/jobs2.min)"
}
floor_line
floor=$(cat "$tmp/floor.min")

# At scale: a long synthetic recording (cached between runs in LONG_REC).
long_rec=${LONG_REC:-/tmp/depthgrasp-convert-bench-$long}
if [ ! -f "$long_rec/INDEX.txt" ]; then
  "$bin" synth --scene open-hand --frames "$long" --seed 1 -o "$long_rec" --overwrite >/dev/null
fi
names=(); cmds=()
add peer "$peer @IN@ $tmp/out"
add floor "$floor_cmd"
add jobs1 "$ours pcd --organized --jobs 1"
add jobs2 "$ours pcd --organized --jobs 2"
saved=$repeats; repeats=${LONG_REPEATS:-3}
echo "== synthetic open-hand ($long frames), medians of $repeats alternating runs"
run_set "$long_rec" "$long"
sets+=("$(json_set "synth open-hand" "$long")")
floor_line
long_floor=$(cat "$tmp/floor.min")
repeats=$saved

mkdir -p benchmarks/results
echo "{\"benchmark\": \"convert to organised binary PCD against plain_pcl_convert\", \"repeats\": $repeats, \"cores\": $(nproc), \"io_floor_s\": $floor, \"io_floor_long_s\": $long_floor, \"time_over_pcd\": $over_pcd, \"memory_above_peer_frames\": $mem_frames, \"sets\": [$(IFS=,; echo "${sets[*]}")]}" >benchmarks/results/convert_scaling.json
echo "wrote benchmarks/results/convert_scaling.json"
