#!/usr/bin/env bash
# collide_mpi under mpirun with 1 to 4 ranks on this machine: the pairs equal `collide run`'s on
# random scenes (slow and fast motion, so that objects migrate and slabs are recomputed), with
# ghosts; bad input gives one error line and a non-zero exit. Skipped (77) without Open MPI.
set -u
collide=${COLLIDE:?set COLLIDE to the collide binary}
mpi=${COLLIDE_MPI:-$(dirname "$collide")/collide_mpi}
# The reason goes on a "SKIP: " line, which scripts/test lists.
if [ ! -x "$mpi" ]; then
  echo "SKIP: collide_mpi is not built: Open MPI was not found at configure time (Debian: libopenmpi-dev)"
  exit 77
fi
if ! command -v mpirun >/dev/null; then echo "SKIP: mpirun is not on PATH (Debian: openmpi-bin)"; exit 77; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# Two cores run four ranks: oversubscribe; CI runs as root.
launch() { mpirun --oversubscribe --allow-run-as-root -np "$@"; }
passed=0
failed=0
pass() { passed=$((passed + 1)); }
fail() { echo "FAIL: $*"; failed=$((failed + 1)); }

seed=${COLLIDE_TEST_SEED:-$RANDOM}
echo "scenes from seed $seed (replay with COLLIDE_TEST_SEED=$seed)"
for speed in slow fast; do
  scene="$work/$speed"
  "$collide" generate brownian --objects 500 --speed $speed --frames 10 --density 0.12 --seed "$seed" --out "$scene" -q
  for narrow in obb-tree all-triangles; do
    "$collide" run --mesh "$scene/mesh.inp" --trans "$scene/trans" --objects 500 --narrow $narrow -q >"$work/single"
    [ -s "$work/single" ] || { fail "$speed: no pair at all, the scene tests nothing"; continue; }
    for np in 1 2 3 4; do
      if launch $np "$mpi" --mesh "$scene/mesh.inp" --trans "$scene/trans" --objects 500 --narrow $narrow \
        >"$work/ranks" 2>"$work/summary" && cmp -s "$work/single" "$work/ranks"; then
        pass
      else
        fail "$speed $narrow, $np ranks: pairs differ from collide run ($(tail -1 "$work/summary"))"
      fi
    done
    # Four ranks must have exchanged ghosts and migrated objects, or the comparison proved little.
    if grep -qE "[1-9][0-9]* ghosts a frame" "$work/summary" && grep -qE " [1-9][0-9]* migrations" "$work/summary"; then
      pass
    else
      fail "$speed: no ghosts or migrations with 4 ranks: $(cat "$work/summary")"
    fi
  done
done
# A tight rebalancing tolerance recomputes the slabs nearly every frame; the pairs stay the same.
"$collide" run --mesh "$work/fast/mesh.inp" --trans "$work/fast/trans" --objects 500 -q >"$work/single"
launch 4 "$mpi" --mesh "$work/fast/mesh.inp" --trans "$work/fast/trans" --objects 500 --rebalance 0.01 \
  >"$work/ranks" 2>"$work/summary"
if cmp -s "$work/single" "$work/ranks" && grep -qE " ([2-9]|[1-9][0-9]+) rebalances" "$work/summary"; then
  pass
else
  fail "rebalancing every frame: $(tail -1 "$work/summary")"
fi
# Other broad phases and box kinds on the ranks.
for broad in sort-sweep brute-force; do
  "$collide" run --mesh "$work/fast/mesh.inp" --trans "$work/fast/trans" --objects 500 --bounds tight -q >"$work/single"
  launch 3 "$mpi" --mesh "$work/fast/mesh.inp" --trans "$work/fast/trans" --objects 500 --broad $broad --bounds tight -q \
    >"$work/ranks" 2>/dev/null
  if cmp -s "$work/single" "$work/ranks"; then pass; else fail "$broad, tight boxes, 3 ranks: pairs differ"; fi
done

# Bad input: a non-zero exit and exactly one error line of ours naming the file.
launch 2 "$mpi" --mesh "$work/nowhere.inp" --trans "$work/fast/trans" --objects 500 >"$work/out" 2>"$work/err"
rc=$?
ours=$(grep -c "^collide_mpi: error:" "$work/err")
if [ $rc -ne 0 ] && [ "$ours" -eq 1 ] && grep -q "nowhere.inp" "$work/err" && [ ! -s "$work/out" ]; then
  pass
else
  fail "missing mesh: rc $rc, $ours error lines: $(head -3 "$work/err")"
fi

# Out of memory on a rank: it names the rank and the frame, and every rank ends (none waits for it in
# the next exchange). 20,000 triangles in one place are 2e8 candidate pairs, more than 1.5 GB holds.
if [ -n "${COLLIDE_SANITIZED:-}" ]; then
  echo "SKIP: out of memory under ulimit -v: a sanitized build ($COLLIDE_SANITIZED) cannot run under an address space limit"
else
  printf '1\n0 0 0 1 0 0 0 1 0\n' >"$work/tri.inp"
  yes '1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1' | head -20000 >"$work/heap"
  # The limit binds the ranks alone: mpirun itself may reserve more address space than that.
  timeout 120 mpirun --oversubscribe --allow-run-as-root -np 2 sh -c 'ulimit -v 1500000 && exec "$0" "$@"' "$mpi" \
    --mesh "$work/tri.inp" --trans "$work/heap" --objects 20000 --broad brute-force -q >"$work/out" 2>"$work/err"
  rc=$?
  if [ $rc -ne 0 ] && [ $rc -ne 124 ] && grep -qE "^collide_mpi: error: rank [01]: out of memory while detecting frame 0 of 1$" "$work/err"; then
    pass
  else
    fail "out of memory on a rank: rc $rc: $(head -3 "$work/err")"
  fi
fi

echo "mpi: $passed passed, $failed failed"
[ $failed -eq 0 ]
