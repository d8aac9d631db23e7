#!/usr/bin/env bash
# scripts/gpu-peers without a network: a small tree that imports as `warp` is split into parts,
# staged in two calls, joined and unpacked; a missing part and a damaged part are refused.
set -u
peers=${GPU_PEERS:?set GPU_PEERS to scripts/gpu-peers}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0
pass() { passed=$((passed + 1)); }
fail() { echo "FAIL: $*"; failed=$((failed + 1)); }

# A stand-in for Warp: its version where the unpack checks it, and incompressible bytes so that
# the archive takes several parts.
mkdir -p "$work/site/warp/bin"
printf 'version = "0.0.test"\n' >"$work/site/warp/config.py"
: >"$work/site/warp/__init__.py"
head -c 20000 /dev/urandom >"$work/site/warp/bin/warp.so"
COLLIDE_PEER_PART_SIZE=6K "$peers" split "$work/site" "$work/parts" >"$work/log" 2>&1 || fail "split: $(cat "$work/log")"
parts=("$work"/parts/peers-site.tar.xz.part-*)
if [ "${#parts[@]}" -ge 3 ]; then pass; else fail "split gave ${#parts[@]} parts, expected 3 or more"; fi

# The first call stages all parts but the last; the unpack finds one missing and exits 3.
"$peers" stage "$work/stage" "$work/parts/peers-site.sha256" "${parts[@]:0:${#parts[@]}-1}" >"$work/log" 2>&1
"$peers" unpack "$work/stage" >"$work/log" 2>&1
rc=$?
if [ $rc -eq 3 ] && grep -q "lacks $(basename "${parts[-1]}")" "$work/log"; then pass; else
  fail "unpack with a part missing: exit $rc: $(cat "$work/log")"
fi

# The next call stages the last part: the unpack gives the tree back, byte for byte.
"$peers" stage "$work/stage" "${parts[-1]}" >"$work/log" 2>&1
"$peers" unpack "$work/stage" "$work/site-back" >"$work/log" 2>&1
rc=$?
if [ $rc -eq 0 ] && [ "$(tail -1 "$work/log")" = "export PYTHONPATH=$work/site-back" ] &&
  grep -q "Warp 0.0.test unpacked" "$work/log" && diff -r "$work/site" "$work/site-back" >/dev/null; then pass; else
  fail "unpack: exit $rc: $(cat "$work/log")"
fi

# A damaged part: refused by its checksum, nothing unpacked. The byte is flipped, not overwritten
# with a constant, which random bytes would already hold once in 256 runs.
damaged="$work/stage/$(basename "${parts[1]}")"
byte=$(od -An -tu1 -j100 -N1 "$damaged" | tr -d ' ')
printf "\\$(printf '%03o' $((byte ^ 255)))" | dd of="$damaged" bs=1 seek=100 conv=notrunc 2>/dev/null
"$peers" unpack "$work/stage" "$work/site-bad" >"$work/log" 2>&1
rc=$?
if [ $rc -eq 2 ] && grep -q "does not match" "$work/log" && [ ! -e "$work/site-bad" ]; then pass; else
  fail "unpack of a damaged part: exit $rc: $(cat "$work/log")"
fi

echo "gpu-peers: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
