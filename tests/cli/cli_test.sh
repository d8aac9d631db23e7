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
printf '2\n0.0 0.0 0.0 1.0 0.0 0.0 0.0 1.0 0.0\n' >"$work/short.inp"

run() { "$collide" run --mesh "$1" --trans "$2" --objects "$3" "${@:4}"; }
expect_error "missing mesh" "nowhere.inp" "cannot open" -- run "$work/nowhere.inp" "$work/id" 1
expect_error "missing trans" "nowhere.trans" "cannot open" -- run "$work/tri.inp" "$work/nowhere.trans" 1
expect_error "non-numeric token" "word.inp:2" "'x'" -- run "$work/word.inp" "$work/id" 1
expect_error "short mesh" "short.inp" "ends early" -- run "$work/short.inp" "$work/id" 1
expect_error "endless binary mesh" "/dev/zero:1" "not text" -- run /dev/zero "$work/id" 1
printf '100000000\n0 0 0\n' >"$work/declared.inp"
expect_error "count beyond the file" "declared.inp:1" "declares 100000000 triangles" -- run "$work/declared.inp" "$work/id" 1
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
printf '{"meshes": [{"generator": "sphere"}],\n "objects": [{"position": [1e400, 0, 0]}]}' >"$work/huge.json"
expect_error "number beyond a double" "huge.json:2" "objects[0].position[0]" "out of range" -- \
  "$collide" simulate --scene "$work/huge.json"
printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 1431655767\n' >"$work/far.obj"
printf '{"meshes": [{"file": "far.obj"}], "objects": [{}]}' >"$work/far.json"
expect_error "OBJ index beyond its vertices" "far.obj:5" "vertex 1431655767" -- "$collide" simulate --scene "$work/far.json"
printf '{"meshes": [{"generator": "sphere"}], "objects": [{}], "frames": 2, "frames": 3}' >"$work/twice.json"
expect_error "duplicate key" "twice.json" "key 'frames' appears twice" -- "$collide" simulate --scene "$work/twice.json"
expect_error "bench output flag" "--benchmark_out" "--out-dir" -- "$collide" bench --suite quick --benchmark=--benchmark_out=x.json
# Listing a suite's cases runs nothing and writes no result file.
mkdir -p "$work/listed"
if "$collide" bench --suite quick --out-dir "$work/listed" --benchmark=--benchmark_list_tests=true 2>/dev/null | grep -q '^quick/' &&
  [ -z "$(ls -A "$work/listed")" ]; then pass; else fail "bench listing: no cases, or a file in $work/listed: $(ls "$work/listed")"; fi

# A Python peer (bench/peers) whose answer breaks its format stops the run: one error line naming the
# answer's line, a non-zero exit, no result file. One that cannot run is skipped with its reason.
mkdir -p "$work/peer"
cat >"$work/peer/warp_peer.py" <<'PEER'
import sys
out = sys.argv[sys.argv.index("--out") + 1]
answer = "peer warp 0.0 cpu\n" if "--probe" in sys.argv else "collide-peer 1\npeer warp 0.0 cpu float\nframes 1\nframe 0 1\n5 2\n"
open(out, "w").write(answer)
PEER
peer_case='N:1024/T:8/broad:warp/narrow:warp/precision:float'
COLLIDE_PEER_DIR="$work/peer" "$collide" bench --suite peers --filter "$peer_case" --out-dir "$work/peer-out" \
  >"$work/out" 2>"$work/err"
rc=$?
if [ $rc -ne 0 ] && [ "$(grep -c error "$work/err")" -eq 1 ] &&
  grep -q "^collide: error: the warp peer's answer: line 5: .*'5 2'" "$work/err" &&
  ! ls "$work/peer-out"/*/peers-filtered.json >/dev/null 2>&1; then pass; else
  fail "malformed peer answer: exit $rc, $(cat "$work/err")"
fi
COLLIDE_PEER_PYTHON=/nonexistent/python3 "$collide" bench --suite peers --filter 'N:1024/T:8/broad:cell-sweep/' \
  --out-dir "$work/peer-skip" >/dev/null 2>&1
if grep -q "broad:warp/narrow:warp/precision:double: /nonexistent/python3" "$work/peer-skip"/*/peers-filtered.json; then
  pass
else
  fail "a peer that cannot run is not listed as skipped with its reason"
fi

# collide bench on the user's own scene: each requested pair's rows, named for the scene, the pair
# and the options away from their defaults, with no error against the oracle; a recorded run
# (--mesh/--trans, text or binary poses) too. A bad strategy, option or combination is one line, a
# non-zero exit, and no result file written (an earlier one left as it was).
bench_rows() {  # result file, objects, expected names (without /manual_time)...
  python3 -c "
import json, sys
rows = json.load(open(sys.argv[1]))['benchmarks']
names = [r['name'] for r in rows]
assert names == [n + '/manual_time' for n in sys.argv[3:]], names
for r in rows:
    assert r['false_negatives'] == 0 and r['false_positives'] == 0 and r['oracle_pairs'] > 0, r
    assert r['objects'] == int(sys.argv[2]), r
" "$@"
}
"$collide" generate brownian --objects 500 --frames 4 --out "$work/bs" 2>/dev/null
bs=scene-bs/scene:bs/N:500/T:24/broad:cell-sweep/narrow:obb-tree
if "$collide" bench --scene "$work/bs/scene.json" --broad cell-sweep --narrow obb-tree --min-time 0.01 \
     --out-dir "$work/bench" >/dev/null 2>"$work/bench.err" &&
  bench_rows "$work"/bench/*/scene-bs.json 500 "$bs/precision:double"; then
  pass
else
  fail "bench --scene: $(tail -2 "$work/bench.err")"
fi
if "$collide" bench --scene "$work/bs/scene.json" --broad cell-sweep --narrow obb-tree --precision float --threads 1 \
     --static off --min-time 0.01 --out-dir "$work/bench-options" >/dev/null 2>"$work/bench.err" &&
  bench_rows "$work"/bench-options/*/scene-bs.json 500 "$bs/precision:float/static:off/threads:1" &&
  python3 -c "
import json, sys
params = json.load(open(sys.argv[1]))['benchmarks'][0]['params']
assert (params['precision'], params['threads'], params['static']) == ('float', '1', 'off'), params
" "$work"/bench-options/*/scene-bs.json; then
  pass
else
  fail "bench --scene with options: $(tail -2 "$work/bench.err")"
fi
cp "$work"/bench/*/scene-bs.json "$work/earlier.json"
expect_error "bench, an unknown strategy" "unknown narrow strategy 'bogus'" "known: obb-tree" -- \
  "$collide" bench --scene "$work/bs/scene.json" --broad cell-sweep --narrow bogus --out-dir "$work/bench"
if cmp -s "$work"/bench/*/scene-bs.json "$work/earlier.json" && [ "$(ls "$work"/bench/*/)" = scene-bs.json ]; then
  pass
else
  fail "bench with an unknown strategy touched the results: $(ls -R "$work/bench")"
fi
expect_error "bench, nothing left to run" "no case of scene-bs can run here" "obb-tree computes in the first object's frame only" -- \
  "$collide" bench --scene "$work/bs/scene.json" --broad cell-sweep --narrow obb-tree --frame world \
  --out-dir "$work/bench-none"
if [ -e "$work/bench-none" ]; then fail "bench with nothing to run wrote $(ls -R "$work/bench-none")"; else pass; fi
expect_error "bench, a bad option value" "--threads is an integer from 0 to 1024, not 'many'" -- \
  "$collide" bench --scene "$work/bs/scene.json" --broad cell-sweep --threads many --out-dir "$work/bench-none"
expect_error "bench, an option no strategy benchmarked takes" "--sweep-axis" "none of the strategies" -- \
  "$collide" bench --scene "$work/bs/scene.json" --broad linked-list --narrow obb-tree --sweep-axis 0 \
  --out-dir "$work/bench-none"
expect_error "bench, an option with a suite" "--precision goes with --scene or --mesh/--trans" -- \
  "$collide" bench --suite quick --precision float --out-dir "$work/bench-none"
expect_error "bench, a scene and a run" "one scene at a time" -- \
  "$collide" bench --scene "$work/bs/scene.json" --mesh "$work/bs/mesh.inp" --trans "$work/bs/trans"
expect_error "bench, a mesh without its transforms" "--mesh and --trans" -- \
  "$collide" bench --mesh "$work/bs/mesh.inp" --objects 500
expect_error "bench, text transforms without --objects" "--objects is required" -- \
  "$collide" bench --mesh "$work/bs/mesh.inp" --trans "$work/bs/trans" --out-dir "$work/bench-none"
if [ -f "$data/trans" ]; then
  nbody=replay-vcollide-nbody/scene:vcollide-nbody/N:20/T:36/broad:cell-sweep/narrow:obb-tree/precision:double
  if "$collide" bench --mesh "$data/obj20.inp" --trans "$data/trans" --objects 20 --broad cell-sweep \
       --narrow obb-tree --min-time 0.01 --out-dir "$work/bench" >/dev/null 2>"$work/bench.err" &&
    bench_rows "$work"/bench/*/replay-vcollide-nbody.json 20 "$nbody"; then
    pass
  else
    fail "bench --mesh/--trans on the sample: $(tail -2 "$work/bench.err")"
  fi
fi
"$collide" generate brownian --objects 100 --frames 3 --replay on --pose-format binary --out "$work/bb" 2>/dev/null
if "$collide" bench --mesh "$work/bb/mesh.inp" --trans "$work/bb/trans.poses" --broad cell-sweep --narrow obb-tree \
     --min-time 0.01 --out-dir "$work/bench" >/dev/null 2>"$work/bench.err" &&
  bench_rows "$work"/bench/*/replay-bb.json 100 "replay-bb/scene:bb/N:100/T:24/broad:cell-sweep/narrow:obb-tree/precision:double"; then
  pass
else
  fail "bench --mesh/--trans on binary poses: $(tail -2 "$work/bench.err")"
fi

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
  # An object count that divides the sample's poses but not its layout (20 objects, 100 frames):
  # refused, the error naming the layout, unless the frame count is stated too. A count the file
  # cannot hold is refused before it is allocated.
  expect_error "objects, not the layout" "trans" "100 frames of 20 objects, not as 50 frames of 40" "--frames 50" -- \
    run "$data/obj20.inp" "$data/trans" 40
  expect_error "objects, not the layout" "trans" "not as 200 frames of 10" -- run "$data/obj20.inp" "$data/trans" 10
  if run "$data/obj20.inp" "$data/trans" 40 --frames 50 -q >/dev/null; then pass; else fail "--objects 40 --frames 50"; fi
  expect_error "frames, not the file's" "trans" "50 frames of 40 objects, not 51" -- \
    run "$data/obj20.inp" "$data/trans" 40 --frames 51
  expect_error "objects beyond the file" "trans" "a frame of 1000000000 objects" "hold at most" -- \
    run "$data/obj20.inp" "$data/trans" 1000000000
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

# generate's replay line runs when pasted where the user stands: each path quoted where the shell
# would split it, the program as invoked where that names it (a relative path), and the program's own
# path where argv[0] names nothing the shell would find (exec -a, no such program on PATH).
odd="$work/an odd folder's name"
line=$( (exec -a collide "$collide" generate two-spheres --out "$odd") 2>&1 | sed -n 's/^replay: //p')
# shellcheck disable=SC2123  # no PATH on purpose: the pasted line must not need it
if [ -n "$line" ] && [ "$(cd "$work" && PATH=/nowhere && eval "$line -q" 2>&1)" = "46 0 1" ]; then
  pass
else
  fail "generate's replay line does not run when pasted: $line"
fi
bindir=$(dirname "$collide")
line=$(cd "$bindir" && "./$(basename "$collide")" generate two-spheres --out "$work/relative" 2>&1 | sed -n 's/^replay: //p')
if [[ $line == "./$(basename "$collide") run "* ]] && [ "$(cd "$bindir" && eval "$line -q" 2>&1)" = "46 0 1" ]; then
  pass
else
  fail "generate's replay line, invoked by a relative path: $line"
fi

# Out of memory: one line that names what ran out (the frame), exit 3, never an abort. 20,000
# triangles in one place are 2e8 candidate pairs, more than a 1 GB address space holds. ASan reserves
# terabytes of address space, so a sanitized build cannot run under a limit.
if [ -n "${COLLIDE_SANITIZED:-}" ]; then
  echo "SKIP: out of memory under ulimit -v: a sanitized build ($COLLIDE_SANITIZED) cannot run under an address space limit"
else
  limited() { (ulimit -v 1000000 && exec "$@"); }
  yes '1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1' | head -20000 >"$work/heap"
  expect_error "out of memory in run" "out of memory while detecting frame 0 of 1" "heap" -- \
    limited "$collide" run --mesh "$work/tri.inp" --trans "$work/heap" --objects 20000 --broad brute-force -q
  awk 'BEGIN { printf "{\"frames\": 1, \"meshes\": [{\"generator\": \"cube\"}], \"objects\": [" }
       { printf "%s{\"mesh\": 0, \"position\": [0, 0, 0]}", (NR > 1 ? ", " : "") } END { print "]}" }' "$work/heap" >"$work/heap.json"
  expect_error "out of memory in simulate" "out of memory while simulating frame 0 of 1" -- \
    limited "$collide" simulate --scene "$work/heap.json" --broad brute-force -q
  limited "$collide" simulate --scene "$work/heap.json" --broad brute-force -q >/dev/null 2>&1
  rc=$?
  if [ $rc -eq 3 ]; then pass; else fail "out of memory: exit $rc, not 3"; fi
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

# Every family: generate writes a scene that simulate reads, and replay files that replay the
# simulation's pairs. Without --count it detects nothing and prints no pair count; with it, the
# count is the simulation's.
objects_of() { python3 -c "import json, sys; print(len(json.load(open(sys.argv[1]))['objects']))" "$1"; }
for family in "brownian --objects 120 --density 0.2 --frames 8" "brownian --objects 120 --density 0.2 --speed fast --frames 8" \
              "mixed-sizes --objects 120 --density 0.2 --frames 8" \
              "ground --objects 40 --terrain-triangles 2000 --resting 0.5 --frames 8" "pile --objects 27 --frames 8" \
              "clusters --objects 120 --clusters 3 --frames 8" "big-meshes --triangles 400 --frames 8" \
              "big-meshes --mesh blob --objects 3 --triangles 300 --frames 8" "sphere-pairs --pairs 8" "two-spheres"; do
  name=${family// /_}
  dir="$work/gen-$name"
  # shellcheck disable=SC2086  # the family and its flags, word by word
  if ! "$collide" generate $family --out "$dir" 2>"$dir.err"; then fail "generate $family: $(cat "$dir.err")"; continue; fi
  if grep -q "colliding pairs" "$dir.err"; then fail "generate $family counted pairs unasked: $(cat "$dir.err")"; fi
  grep -q "^replay: $collide run --mesh $dir/mesh.inp" "$dir.err" || fail "generate $family: no replay line: $(cat "$dir.err")"
  n=$(objects_of "$dir/scene.json")
  if "$collide" simulate --scene "$dir/scene.json" -q >"$dir.sim" && run "$dir/mesh.inp" "$dir/trans" "$n" -q >"$dir.rep" &&
     cmp -s "$dir.sim" "$dir.rep" && [ -s "$dir.sim" ]; then
    pass
  else
    fail "generate $family: simulate and replay disagree, or no pair at all ($(wc -l <"$dir.sim") and $(wc -l <"$dir.rep") lines)"
  fi
  # shellcheck disable=SC2086
  "$collide" generate $family --out "$dir-count" --count --replay off 2>"$dir.count"
  if grep -q "colliding pairs" "$dir.count" && grep -q ", $(wc -l <"$dir.sim") colliding pairs" "$dir.count" &&
     [ ! -e "$dir-count/trans" ] && grep -q "^simulate: $collide simulate --scene $dir-count/scene.json" "$dir.count"; then
    pass
  else
    fail "generate $family --count --replay off: $(cat "$dir.count")"
  fi
done
# --static: the same pairs with it and without. On the pile, whose floor tiles are fixed, it answers
# the tiles' pairs as the frame before, and the summary says how many.
pile="$work/gen-pile_--objects_27_--frames_8"
n=$(objects_of "$pile/scene.json")
if run "$pile/mesh.inp" "$pile/trans" "$n" --static off >"$work/static-off" 2>"$work/static-off.err" &&
   run "$pile/mesh.inp" "$pile/trans" "$n" --static on >"$work/static-on" 2>"$work/static-on.err" &&
   cmp -s "$work/static-off" "$work/static-on" && [ -s "$work/static-on" ] &&
   grep -q "answered as the frame before" "$work/static-on.err" &&
   ! grep -q "answered as the frame before" "$work/static-off.err"; then
  pass
else
  fail "--static on and off: $(cat "$work/static-on.err" "$work/static-off.err")"
fi
# --upload-ahead: a GPU broad phase replaying the pile uploads each next frame while this one is
# detected; the pairs are the CPU's either way, and with the poses sent rigid in double
# (--pose-upload rigid, staged). Without a GPU, skipped.
expect_error "a bad --upload-ahead" "--upload-ahead" -- run "$pile/mesh.inp" "$pile/trans" "$n" --upload-ahead maybe
expect_error "a bad --pose-upload" "--pose-upload" -- run "$pile/mesh.inp" "$pile/trans" "$n" --pose-upload quaternion
if run "$pile/mesh.inp" "$pile/trans" "$n" --broad gpu-cell-sweep --narrow gpu-all-triangles --upload-ahead on \
     >"$work/ahead-on" 2>"$work/ahead.err" &&
   run "$pile/mesh.inp" "$pile/trans" "$n" --broad gpu-cell-sweep --narrow gpu-all-triangles --upload-ahead off \
     >"$work/ahead-off" 2>>"$work/ahead.err" &&
   run "$pile/mesh.inp" "$pile/trans" "$n" --broad gpu-cell-sweep --narrow gpu-all-triangles --pose-upload rigid \
     >"$work/rigid" 2>>"$work/ahead.err"; then
  if cmp -s "$work/ahead-on" "$work/static-off" && cmp -s "$work/ahead-off" "$work/static-off" &&
     cmp -s "$work/rigid" "$work/static-off"; then pass
  else fail "--upload-ahead on and off, --pose-upload rigid: not the CPU's pairs"; fi
elif grep -q "needs a GPU\|needs a build with CUDA\|unknown broad strategy 'gpu-cell-sweep'" "$work/ahead.err"; then
  echo "SKIP: --upload-ahead: $(head -1 "$work/ahead.err")"
else
  fail "--upload-ahead: $(cat "$work/ahead.err")"
fi
# A mesh file for the big meshes: two copies of it, a gap apart.
printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nf 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 3 4 8 7\nf 2 3 7 6\nf 1 5 8 4\n' >"$work/box.obj"
if "$collide" generate big-meshes --mesh "$work/box.obj" --frames 8 --out "$work/gen-box" -q &&
   "$collide" simulate --scene "$work/gen-box/scene.json" -q >"$work/gen-box.sim" &&
   [ "$(cut -d' ' -f1 "$work/gen-box.sim" | tr '\n' ' ')" = "4 5 6 7 " ]; then
  pass
else
  fail "big-meshes of a mesh file: apart for half the run, then touching: $(tr '\n' ' ' <"$work/gen-box.sim")"
fi
# The help lists every family and its own flags.
"$collide" generate --help >"$work/gen-help"
for word in two-spheres sphere-pairs brownian mixed-sizes ground pile clusters big-meshes --min-size --max-size \
            --terrain-triangles --bumps --relief --resting --gap --layers --gravity --overlap --clusters \
            --cluster-density --count --replay --speed; do
  grep -q -- "$word" "$work/gen-help" || fail "generate --help does not name $word"
done
pass
# A bad value or a flag of another family: one line, exit 2, no scene written.
expect_usage_error() {
  local name=$1; shift
  "$@" >"$work/out" 2>"$work/err"
  local rc=$?
  if [ $rc -ne 2 ] || [ "$(wc -l <"$work/err")" -ne 1 ] || [ -e "$work/nothing/scene.json" ]; then
    fail "$name: exit $rc, $(wc -l <"$work/err") lines: $(cat "$work/err")"
  else
    pass
  fi
}
g() { "$collide" generate "$@" --out "$work/nothing"; }
expect_usage_error "unknown family" g teapots
expect_usage_error "a flag of another family" g brownian --clusters 3
expect_usage_error "a flag of no family" g ground --pairs 3
expect_usage_error "sizes upside down" g mixed-sizes --min-size 5 --max-size 1
expect_usage_error "zero size" g mixed-sizes --min-size 0
expect_usage_error "resting fraction" g ground --resting 1.5
expect_usage_error "negative gravity" g pile --gravity -1
expect_usage_error "pile without response" g pile --response none
expect_usage_error "density out of range" g clusters --density 2
expect_usage_error "clusters too dense" g clusters --density 0.5
expect_usage_error "zero gap" g big-meshes --gap 0
expect_usage_error "missing mesh file" g big-meshes --mesh "$work/nowhere.obj"
expect_usage_error "bad speed" g ground --speed warp
expect_usage_error "bad replay" g brownian --replay sometimes
expect_usage_error "zero objects" g clusters --objects 0
# The terrain takes the range its help states, small test terrains included; beyond it, the flag named.
if grep -qF "terrain's triangles, about (2 to 10^8" "$work/gen-help" &&
   "$collide" generate ground --objects 8 --terrain-triangles 5000 --frames 2 --out "$work/small-terrain" -q; then
  pass
else
  fail "--terrain-triangles: the help's range is not 2 to 10^8, or 5000 is refused"
fi
expect_error "terrain beyond 10^8" "--terrain-triangles" "2 to 10^8" "got 100000001" -- \
  g ground --terrain-triangles 100000001
expect_error "pose format without replay files" "--pose-format" "--replay off writes none" -- \
  g brownian --pose-format binary --replay off
# Linked tori of 3 segments around cannot link apart; 21 triangles give 4, the least that can.
expect_error "linked tori too coarse" "big-meshes" "at least 21 triangles" "--triangles" "got 20" -- \
  g big-meshes --triangles 20
"$collide" generate big-meshes --triangles 21 --frames 4 --out "$work/coarse-tori" -q ||
  fail "big-meshes --triangles 21: refused"
# An output folder that cannot be made: said as such, exit 2 like any bad input.
expect_error "--out under a file" "--out $work/tri.inp/x" "cannot create the output folder" -- \
  "$collide" generate brownian --frames 2 --out "$work/tri.inp/x"
"$collide" generate brownian --frames 2 --out "$work/tri.inp/x" 2>/dev/null
rc=$?
if [ $rc -eq 2 ]; then pass; else fail "--out under a file: exit $rc, not 2"; fi

# The binary pose file: generate writes it, run reads it without --objects, with the text file's pairs.
"$collide" generate brownian --objects 64 --frames 5 --out "$work/bin" --pose-format binary --replay on 2>"$work/bin.err"
"$collide" generate brownian --objects 64 --frames 5 --out "$work/txt" --replay on 2>/dev/null
if [ -f "$work/bin/trans.poses" ] && grep -q "run --mesh $work/bin/mesh.inp --trans $work/bin/trans.poses" "$work/bin.err" &&
   [ "$("$collide" run --mesh "$work/bin/mesh.inp" --trans "$work/bin/trans.poses")" = \
     "$("$collide" run --mesh "$work/txt/mesh.inp" --trans "$work/txt/trans" --objects 64)" ]; then
  pass
else
  fail "binary pose file: $(cat "$work/bin.err")"
fi
expect_error "binary poses, wrong object count" "trans.poses" "header says 64 objects, not 65" -- \
  "$collide" run --mesh "$work/bin/mesh.inp" --trans "$work/bin/trans.poses" --objects 65
expect_error "text poses without --objects" "--objects is required" -- \
  "$collide" run --mesh "$work/txt/mesh.inp" --trans "$work/txt/trans"

# --broad auto and --narrow auto: the reference's pairs on the sample, and the picks said on stderr.
"$collide" run --mesh "$data/obj20.inp" --trans "$data/trans" --objects 20 -q >"$work/ref-pairs"
"$collide" run --mesh "$data/obj20.inp" --trans "$data/trans" --objects 20 --broad auto --narrow auto \
  >"$work/auto-pairs" 2>"$work/auto-err"
if cmp -s "$work/ref-pairs" "$work/auto-pairs" && grep -q "^auto: --broad .*--narrow " "$work/auto-err"; then
  pass
else
  fail "auto strategies: $(head -3 "$work/auto-err")"
fi

# Analytic spheres: generate brownian --shape sphere marks the sphere mesh, --narrow spheres runs on it.
"$collide" generate brownian --shape sphere --objects 64 --frames 3 --out "$work/sph" --replay off 2>/dev/null
if grep -q '"shape": "sphere"' "$work/sph/scene.json" &&
   "$collide" simulate --scene "$work/sph/scene.json" --narrow spheres --precision exact -q >/dev/null &&
   "$collide" simulate --scene "$work/sph/scene.json" --narrow spheres --precision auto -q >/dev/null; then
  pass
else
  fail "analytic spheres"
fi
expect_error "analytic spheres of a cube" "analytic spheres need the sphere mesh" -- \
  "$collide" generate brownian --shape sphere --mesh cube --out "$work/sph-cube"
# Float decides the spheres as double does: the same pairs.
"$collide" simulate --scene "$work/sph/scene.json" --narrow spheres -q >"$work/sph-double" 2>/dev/null
if "$collide" simulate --scene "$work/sph/scene.json" --narrow spheres --precision float -q >"$work/sph-float" &&
   [ -s "$work/sph-double" ] && cmp -s "$work/sph-double" "$work/sph-float"; then
  pass
else
  fail "spheres in float: not double's pairs"
fi

# Analytic boxes: generate brownian --shape box --mesh cube marks the cube, --narrow shapes gives the
# meshes' pairs; --model auto finds a plain cube mesh to be that box, and says so.
"$collide" generate brownian --shape box --mesh cube --objects 64 --frames 3 --density 0.3 --out "$work/box" \
  --replay on 2>/dev/null
# A generated scene of analytic shapes: it declares them, and --narrow shapes gives its meshes' pairs, some.
shapes_give_the_meshes_pairs() {  # scene folder, shape
  grep -q "\"shape\": \"$2\"" "$1/scene.json" &&
    "$collide" simulate --scene "$1/scene.json" --narrow shapes -q >"$1-shapes" &&
    "$collide" simulate --scene "$1/scene.json" --narrow obb-tree -q >"$1-meshes" &&
    cmp -s "$1-shapes" "$1-meshes" && [ -s "$1-shapes" ]
}
if shapes_give_the_meshes_pairs "$work/box" box; then pass; else fail "analytic boxes"; fi
expect_error "analytic boxes of a sphere" "--shape box needs --mesh cube" -- \
  "$collide" generate brownian --shape box --out "$work/box-sphere"
"$collide" generate brownian --mesh cube --objects 64 --frames 3 --replay on --out "$work/cubes" 2>/dev/null
if "$collide" run --mesh "$work/cubes/mesh.inp" --trans "$work/cubes/trans" --objects 64 --narrow shapes \
     --model auto >/dev/null 2>"$work/cubes.err" && grep -q "^model: mesh 0 (12 triangles) as the box" "$work/cubes.err"; then
  pass
else
  fail "--model auto on cubes: $(head -3 "$work/cubes.err")"
fi

# Analytic capsules: generate brownian --shape capsule --mesh capsule marks the capsule, --narrow
# auto picks shapes for it (gpu-spheres where a GPU runs it), which finds contacts; a bad capsule in
# a scene file is one line naming the file, the mesh and the member.
"$collide" generate brownian --shape capsule --mesh capsule --triangles 80 --objects 96 --frames 3 --density 0.3 \
  --out "$work/cap" 2>/dev/null
shapes_here=shapes
"$collide" list | grep -qE '^gpu-spheres +narrow +gpu +yes' && shapes_here=gpu-spheres
if grep -q '"shape": "capsule"' "$work/cap/scene.json" &&
   "$collide" simulate --scene "$work/cap/scene.json" --narrow auto >"$work/cap-shapes" 2>"$work/cap.err" &&
   grep -q -- "^auto: --narrow $shapes_here (the scene declares analytic shapes)" "$work/cap.err" &&
   [ -s "$work/cap-shapes" ]; then
  pass
else
  fail "analytic capsules: $(head -2 "$work/cap.err")"
fi
expect_error "analytic capsules of a sphere" "--shape capsule needs --mesh capsule" -- \
  "$collide" generate brownian --shape capsule --out "$work/cap-sphere"
sed 's/"radius": 0.5/"radius": -0.5/' "$work/cap/scene.json" >"$work/cap-bad.json"
expect_error "a capsule of negative radius" "cap-bad.json: meshes[0].radius: must be a positive number" -- \
  "$collide" simulate --scene "$work/cap-bad.json"

# Analytic convex polytopes: generate brownian --shape convex --mesh polytope marks the polytope,
# --narrow shapes gives the meshes' pairs (the polytope is its mesh); --model auto finds a polytope
# in a mesh file; "convex" on a mesh that is not, one line naming the file and the mesh.
"$collide" generate brownian --shape convex --mesh polytope --triangles 40 --objects 96 --frames 3 --density 0.3 \
  --replay on --out "$work/cvx" 2>/dev/null
if shapes_give_the_meshes_pairs "$work/cvx" convex; then pass; else fail "analytic convex polytopes"; fi
if "$collide" run --mesh "$work/cvx/mesh.inp" --trans "$work/cvx/trans" --objects 96 --narrow shapes --model auto \
     >/dev/null 2>"$work/cvx.err" && grep -q "^model: mesh 0 (40 triangles) as the convex polytope" "$work/cvx.err"; then
  pass
else
  fail "--model auto on polytopes: $(head -3 "$work/cvx.err")"
fi
sed 's/"generator": "polytope"/"generator": "torus"/' "$work/cvx/scene.json" >"$work/cvx-bad.json"
expect_error "convex on a torus" "cvx-bad.json: meshes[0].shape: \"convex\", but the mesh is not a convex polytope" -- \
  "$collide" simulate --scene "$work/cvx-bad.json"

# --model tolerance=EPS: the 200-triangle spheres taken as spheres, said on stderr; a bad value, one line.
"$collide" generate brownian --objects 64 --frames 3 --triangles 200 --replay on --out "$work/model" 2>/dev/null
if "$collide" run --mesh "$work/model/mesh.inp" --trans "$work/model/trans" --objects 64 --narrow spheres \
     --model tolerance=0.05 >/dev/null 2>"$work/model.err" && grep -q "^model: mesh 0 (200 triangles) as the sphere" "$work/model.err"; then
  pass
else
  fail "--model tolerance: $(head -3 "$work/model.err")"
fi
expect_error "--model, a bad value" "--model" "tolerance=EPS" -- \
  "$collide" run --mesh "$work/model/mesh.inp" --trans "$work/model/trans" --objects 64 --model tolerance=1.5
# simulate --model tolerance=0.3: the 24-triangle spheres (0.25 from their bounding spheres) taken as
# those spheres, said on stderr; the spheres meet wherever their meshes do, and more often.
"$collide" generate brownian --objects 256 --frames 3 --response none --out "$work/model24" 2>/dev/null
"$collide" simulate --scene "$work/model24/scene.json" --narrow spheres -q >"$work/model24-meshes" 2>/dev/null
if "$collide" simulate --scene "$work/model24/scene.json" --narrow spheres --model tolerance=0.3 \
     >"$work/model24-spheres" 2>"$work/model24.err" &&
   grep -q "^model: mesh 0 (24 triangles) as the sphere of radius 1 .* within the tolerance 0.3$" "$work/model24.err" &&
   [ "$(wc -l <"$work/model24-spheres")" -gt "$(wc -l <"$work/model24-meshes")" ] && [ -s "$work/model24-meshes" ] &&
   [ -z "$(sort "$work/model24-meshes" | comm -23 - <(sort "$work/model24-spheres"))" ]; then
  pass
else
  fail "simulate --model tolerance=0.3: $(head -3 "$work/model24.err")"
fi
expect_error "simulate --model, a bad value" "--model tolerance=-1" "tolerance=EPS" -- \
  "$collide" simulate --scene "$work/model24/scene.json" --model tolerance=-1
expect_error "bench --model, a bad value" "--model sphere" "tolerance=EPS" -- \
  "$collide" bench --scene "$work/model24/scene.json" --model sphere --out-dir "$work/bench-model"
expect_error "bench --model with a suite" "--model goes with --scene" -- \
  "$collide" bench --suite quick --model auto --out-dir "$work/bench-model"

"$collide" list >"$work/list"
if grep -q "^linked-list *broad *cpu" "$work/list" && grep -q "^obb-tree *narrow *cpu" "$work/list"; then pass; else fail "list"; fi

echo "cli: $passed passed, $failed failed"
[ $failed -eq 0 ]
