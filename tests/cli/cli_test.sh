#!/usr/bin/env bash
# The command line end to end: output format, and for each class of bad input exactly one error
# line on stderr that names the file, nothing on stdout, and a non-zero exit.
set -u
collide=${COLLIDE:?set COLLIDE to the collide binary}
data=${COLLIDE_DATA:?set COLLIDE_DATA to the folder that holds vcollide-nbody/}/vcollide-nbody
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0

pass() { passed=$((passed + 1)); }
fail() { echo "FAIL: $*"; failed=$((failed + 1)); }

# expect_error NAME FRAGMENT... -- COMMAND...: non-zero exit, one stderr line holding each fragment, empty stdout.
expect_error() {
  local name=$1; shift
  local fragments=()
  while [ "$1" != "--" ]; do fragments+=("$1"); shift; done
  shift
  "$@" >"$work/out" 2>"$work/err"
  local rc=$?
  local lines
  lines=$(wc -l <"$work/err")
  if [ $rc -eq 0 ]; then fail "$name: exit 0"; return; fi
  if [ "$lines" -ne 1 ]; then fail "$name: $lines stderr lines: $(cat "$work/err")"; return; fi
  if [ -s "$work/out" ]; then fail "$name: partial output on stdout"; return; fi
  for f in "${fragments[@]}"; do
    grep -qF -- "$f" "$work/err" || { fail "$name: '$f' not in: $(cat "$work/err")"; return; }
  done
  pass
}

printf '1\n0 0 0 1 0 0 0 1 0\n' >"$work/tri.inp"
printf '1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n' >"$work/id"
cat "$work/id" "$work/id" "$work/id" >"$work/three"
printf '1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 2\n' >"$work/proj"
printf '1 2 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n' >"$work/shear"
printf '1\n0 0 0 1 0 0 0 x 0\n' >"$work/word.inp"
printf '2\n0 0 0 1 0 0 0 1 0\n' >"$work/short.inp"

run() { "$collide" run --mesh "$1" --trans "$2" --objects "$3" "${@:4}"; }
expect_error "missing mesh" "nowhere.inp" "cannot open" -- run "$work/nowhere.inp" "$work/id" 1
expect_error "missing trans" "nowhere.trans" "cannot open" -- run "$work/tri.inp" "$work/nowhere.trans" 1
expect_error "non-numeric token" "word.inp:2" "'x'" -- run "$work/word.inp" "$work/id" 1
expect_error "short mesh" "short.inp" "ends early" -- run "$work/short.inp" "$work/id" 1
expect_error "count mismatch" "three" "not a whole number of frames" -- run "$work/tri.inp" "$work/three" 2
expect_error "projective matrix" "proj:5" "frame 1 object 0" "last row" -- run "$work/tri.inp" "$work/proj" 1
expect_error "shear for obb-tree" "shear: frame 0 object 0" "all-triangles" -- run "$work/tri.inp" "$work/shear" 1
expect_error "unknown strategy" "unknown broad strategy 'bubble'" -- run "$work/tri.inp" "$work/id" 1 --broad bubble
expect_error "zero objects" "objects" -- run "$work/tri.inp" "$work/id" 0
expect_error "bad precision" "precision" -- run "$work/tri.inp" "$work/id" 1 --precision half
expect_error "bad triangle layout" "triangle-layout" -- run "$work/tri.inp" "$work/id" 1 --triangle-layout diagonal
expect_error "bad register cap" "register-cap" -- run "$work/tri.inp" "$work/id" 1 --register-cap 64
expect_error "bad one-block choice" "one-block" -- run "$work/tri.inp" "$work/id" 1 --one-block sometimes
expect_error "world frame without its strategy" "obb-tree" "first object's frame only" -- run "$work/tri.inp" "$work/id" 1 --frame world
printf '{"meshes": [{"generator": "sphere"}], "objects": [{"mesh": 3}]}' >"$work/bad.json"
expect_error "bad scene" "bad.json" "objects[0].mesh" -- "$collide" simulate --scene "$work/bad.json"
expect_error "bench output flag" "--benchmark_out" "--out-dir" -- "$collide" bench --suite quick --benchmark=--benchmark_out=x.json
# Listing a suite's cases runs nothing and writes no result file.
mkdir -p "$work/listed"
if "$collide" bench --suite quick --out-dir "$work/listed" --benchmark=--benchmark_list_tests=true 2>/dev/null | grep -q '^quick/' &&
  [ -z "$(ls -A "$work/listed")" ]; then pass; else fail "bench listing: no cases, or a file in $work/listed: $(ls "$work/listed")"; fi

# A sheared pose is fine for all-triangles.
if run "$work/tri.inp" "$work/shear" 1 --narrow all-triangles -q >/dev/null 2>&1; then pass; else fail "all-triangles rejected a shear"; fi

# The sample: sorted "<frame> <i> <j>" lines with i < j, the same in JSON, the same for every strategy.
if [ -f "$data/trans" ]; then
  run "$data/obj20.inp" "$data/trans" 20 -q >"$work/pairs"
  if [ -s "$work/pairs" ] && sort -n -k1,1 -k2,2 -k3,3 -c "$work/pairs" && awk '$2 >= $3 || NF != 3 {exit 1}' "$work/pairs"; then
    pass
  else
    fail "sample output is empty, unsorted or not canonical"
  fi
  run "$data/obj20.inp" "$data/trans" 20 -q --format json >"$work/pairs.json"
  if python3 -c "
import json, sys
doc = json.load(open(sys.argv[1]))
text = [tuple(map(int, l.split())) for l in open(sys.argv[2])]
assert [tuple(p) for p in doc['pairs']] == text and doc['frames'] == 100 and doc['objects'] == 20
" "$work/pairs.json" "$work/pairs"; then pass; else fail "JSON output differs from text output"; fi
  run "$data/obj20.inp" "$data/trans" 20 -q --narrow all-triangles --precision exact >"$work/exact"
  if cmp -s "$work/pairs" "$work/exact"; then pass; else fail "the exact oracle disagrees with the default on the sample"; fi
  # auto says what it picked and why (float: the sample is small and near the origin), and the
  # sample's pairs are the same.
  run "$data/obj20.inp" "$data/trans" 20 --precision auto >"$work/auto" 2>"$work/auto.err"
  if grep -q "^precision auto: float: error bounds float" "$work/auto.err" && cmp -s "$work/pairs" "$work/auto"; then
    pass
  else
    fail "precision auto: $(head -2 "$work/auto.err")"
  fi
  run "$data/obj20.inp" "$data/trans" 20 --precision auto --tolerance 1e-17 >"$work/auto" 2>"$work/auto.err"
  if grep -q "^precision auto: filtered (exact answers)" "$work/auto.err" && cmp -s "$work/pairs" "$work/auto"; then
    pass
  else
    fail "auto at a tolerance no bound meets: $(head -1 "$work/auto.err")"
  fi
  if "$collide" list | grep -q "^fcl "; then  # a narrow phase without the filtered mode
    run "$data/obj20.inp" "$data/trans" 20 --broad fcl --narrow fcl --precision auto --tolerance 1e-17 >"$work/auto" \
      2>"$work/auto.err"
    if grep -q "^precision auto: double, though its bound exceeds" "$work/auto.err"; then pass; else fail "auto capped: $(head -1 "$work/auto.err")"; fi
  fi
  for peer in fcl bullet; do
    if "$collide" list | grep -q "^$peer "; then
      run "$data/obj20.inp" "$data/trans" 20 -q --broad $peer --narrow $peer >"$work/other"
      if cmp -s "$work/pairs" "$work/other"; then pass; else fail "peer $peer differs on the sample"; fi
    fi
  done
  for broad in brute-force sort-sweep; do
    run "$data/obj20.inp" "$data/trans" 20 -q --broad $broad --narrow all-triangles >"$work/other"
    if cmp -s "$work/pairs" "$work/other"; then pass; else fail "$broad x all-triangles differs on the sample"; fi
  done
else
  fail "V-Collide sample not found at $data (COLLIDE_DATA names the folder that holds vcollide-nbody/)"
fi

# generate, then replay what it wrote: the replay finds the same pairs the simulation did.
if "$collide" generate two-spheres --out "$work/ts" -q 2>/dev/null &&
   "$collide" simulate --scene "$work/ts/scene.json" -q >"$work/sim" &&
   run "$work/ts/mesh.inp" "$work/ts/trans" 2 -q >"$work/rep" && cmp -s "$work/sim" "$work/rep" &&
   [ "$(cat "$work/rep")" = "46 0 1" ]; then
  pass
else
  fail "two-spheres: generate, simulate and replay disagree or miss frame 46"
fi

# The census walks the same frames (a CPU simulation's, the scene having a response): of the
# candidates, the one pair in contact in frame 46.
if "$collide" census --scene "$work/ts/scene.json" >"$work/census" 2>"$work/census-err" &&
   grep -q '"colliding": 1,' "$work/census" && grep -q '"frames": 100,' "$work/census"; then
  pass
else
  fail "census of the two spheres: $(cat "$work/census" "$work/census-err")"
fi
expect_error "census of a bad scene" "bad.json" "objects[0].mesh" -- "$collide" census --scene "$work/bad.json"
expect_error "census in exact arithmetic" "precision" -- "$collide" census --scene "$work/ts/scene.json" --precision exact

# The motion on the device needs GPU phases that chain: with CPU ones, one clear error. Where a GPU
# is (the GPU machine runs this script too), the two spheres meet in frame 46 there as well.
expect_error "device motion with CPU phases" "--motion device" -- "$collide" simulate --scene "$work/ts/scene.json" -q --motion device
if "$collide" simulate --scene "$work/ts/scene.json" -q --motion device --broad gpu-cell-sweep --narrow gpu-dfs \
     >"$work/device-sim" 2>"$work/device-err"; then
  if [ "$(cat "$work/device-sim")" = "46 0 1" ]; then pass; else fail "device motion: two spheres: $(cat "$work/device-sim")"; fi
elif grep -q "needs a GPU\|needs a build with CUDA\|unknown broad strategy 'gpu-cell-sweep'" "$work/device-err"; then
  echo "SKIP: device motion: $(cat "$work/device-err")"
else
  fail "device motion: $(cat "$work/device-err")"
fi

"$collide" list >"$work/list"
if grep -q "^linked-list *broad *cpu" "$work/list" && grep -q "^obb-tree *narrow *cpu" "$work/list"; then pass; else fail "list"; fi

echo "cli: $passed passed, $failed failed"
[ $failed -eq 0 ]
