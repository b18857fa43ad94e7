#!/usr/bin/env bash
# Harness throughput with 1, 2 and 4 local shards (docs/scale-out.md): the shipped suite's
# five scenes four times over (20 scenes), every shard a process of its own started at once,
# wall time from the first start to the last exit, then scenes per minute; then the same
# for the frames of `ashlar render --frames`.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --quiet --release --features cli --bin ashlar
dir=$(mktemp -d)
suite="$dir/suite.toml"
: > "$suite"
for copy in 1 2 3 4; do
    for s in showcase:showcase.toml shadows:shadows.toml visibility:visibility.json teaset:teaset.toml curves:curves.toml; do
        name=${s%%:*}; file=${s#*:}
        printf '[[scenes]]\nname = "%s-%s"\nscene = "%s/scenes/%s"\ngolden = "%s/tests/golden/suite/%s.png"\n' \
            "$name" "$copy" "$PWD" "$file" "$PWD" "$name" >> "$suite"
    done
done
echo "| shards | wall s | scenes per minute | speed-up |"
echo "|---|---|---|---|"
base=""
for n in 1 2 4; do
    out="$dir/out-$n"
    start=$(date +%s.%N)
    for i in $(seq 0 $((n - 1))); do
        ./target/release/ashlar harness "$suite" --out "$out" --shard "$i/$n" > /dev/null 2>&1 &
    done
    wait
    end=$(date +%s.%N)
    ./target/release/ashlar merge "$out" > /dev/null
    wall=$(awk "BEGIN { print $end - $start }")
    base=${base:-$wall}
    awk -v n="$n" -v w="$wall" -v b="$base" 'BEGIN { printf "| %d | %.1f | %.1f | %.2f |\n", n, w, 20 * 60 / w, b / w }'
done
rm -rf "$dir"

# The same for `ashlar render --frames`: a 24-frame orbit of the showcase scene.
echo
echo "| shards | wall s | frames per minute | speed-up |"
echo "|---|---|---|---|"
dir=$(mktemp -d)
base=""
for n in 1 2 4; do
    out="$dir/frames-$n"
    start=$(date +%s.%N)
    for i in $(seq 0 $((n - 1))); do
        ./target/release/ashlar render scenes/showcase.toml --frames 24 -o "$out/f-##.png" --shard "$i/$n" > /dev/null 2>&1 &
    done
    wait
    end=$(date +%s.%N)
    ./target/release/ashlar merge "$out" > /dev/null
    wall=$(awk "BEGIN { print $end - $start }")
    base=${base:-$wall}
    awk -v n="$n" -v w="$wall" -v b="$base" 'BEGIN { printf "| %d | %.1f | %.1f | %.2f |\n", n, w, 24 * 60 / w, b / w }'
done
rm -rf "$dir"
