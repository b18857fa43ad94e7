#!/usr/bin/env bash
# Ashlar against two peers drawing the same frames on the same Vulkan driver: a raw-ash
# program with hand-written shaders (in the scene bench's own process, frames interleaved)
# and wgpu (peers/wgpu, a process of its own, compared with Ashlar's frames run alone). ROUNDS rounds, FRAMES frames per scene each,
# the order of Ashlar's process and wgpu's rotated each round; then the medians over the
# rounds and the ratios. Pictures are compared too (pixels differing by more than 8 levels).
#
#   bash scripts/bench-peers.sh            # ROUNDS=4 FRAMES=15
#   ROUNDS=2 FRAMES=8 bash scripts/bench-peers.sh
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${ROUNDS:-4}
frames=${FRAMES:-15}
dir=target/peer-scenes
log=target/bench-peers.log
cargo build --release --quiet --bench scene
cargo build --release --quiet -p ashlar-peer-wgpu
: > "$log"
ashlar() { cargo bench --quiet --bench scene -- --peers --frames "$frames" --export "$dir" 2>&1 | tee -a "$log" | grep -E "^(peer-result|peer-startup|  against|[a-z0-9,]+.*1920x1080)"; }
wgpu() { ./target/release/ashlar-peer-wgpu "$dir" "$frames" 2>&1 | grep -v XDG_RUNTIME_DIR | tee -a "$log"; }
for r in $(seq 1 "$rounds"); do
    echo "== round $r"
    # The first round must export the scenes before wgpu can draw them.
    if [ $((r % 2)) -eq 1 ]; then ashlar; wgpu; else wgpu; ashlar; fi
done
python3 - "$log" <<'PY'
import re, statistics, sys
alone, ours, raw, wg, differ = {}, {}, {}, {}, {}
for line in open(sys.argv[1]):
    m = re.match(r"peer-result (\S+) ([\d.]+) ([\d.]+) ([\d.]+)", line)
    if m:
        alone.setdefault(m[1], []).append(float(m[2]))
        ours.setdefault(m[1], []).append(float(m[3])); raw.setdefault(m[1], []).append(float(m[4]))
    m = re.match(r"wgpu (\S+): median ([\d.]+) ms.*by more than 8 levels: (\S+)", line)
    if m:
        wg.setdefault(m[1], []).append(float(m[2])); differ[m[1]] = m[3]
print("\n| scene | Ashlar ms (interleaved) | raw ash ms (interleaved) | Ashlar / raw ash (goal <= 1.10) | Ashlar ms (alone) | wgpu ms (alone) | Ashlar / wgpu (goal <= 1.00) | wgpu pixels off |")
print("|---|---|---|---|---|---|---|---|")
for name in sorted(ours):
    a, r, al = statistics.median(ours[name]), statistics.median(raw[name]), statistics.median(alone[name])
    w = statistics.median(wg[name]) if name in wg else float("nan")
    print(f"| {name} | {a:.1f} | {r:.1f} | {a / r:.3f} | {al:.1f} | {w:.1f} | {al / w:.3f} | {differ.get(name, '-')} |")
print(f"\nmedians over {len(next(iter(ours.values())))} rounds; the raw-ash peer's pictures are checked in the scene bench's 'against' lines")
start, wstart = {}, {}
for line in open(sys.argv[1]):
    m = re.match(r"peer-startup (\S+) ([\d.]+)", line)
    if m:
        start.setdefault(m[1], []).append(float(m[2]))
    m = re.match(r"wgpu-startup (\S+) ([\d.]+)", line)
    if m:
        wstart.setdefault(m[1], []).append(float(m[2]))
print("\nStart-up, from OBJ files on disk to ready to draw, on a device already made:\n")
print("| scene | Ashlar ms | wgpu + tobj ms | Ashlar / wgpu (goal <= 1.00) |")
print("|---|---|---|---|")
for name in sorted(wstart):
    a, w = statistics.median(start[name]), statistics.median(wstart[name])
    print(f"| {name} | {a:.0f} | {w:.0f} | {a / w:.3f} |")
PY
