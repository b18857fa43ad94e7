#!/usr/bin/env bash
# Harness throughput with 1, 2 and 4 local shards (docs/scale-out.md): the shipped suite's
# five scenes four times over (20 scenes), every shard a process of its own started at once,
# wall time from the first start to the last exit, then scenes per minute; then the same
# for the frames of `ashlar render --frames` (a 24-frame orbit of the showcase).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --quiet --release -p ashlar-cli
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
suite="$dir/suite.toml"
: > "$suite"
for copy in 1 2 3 4; do
    for s in showcase:showcase.toml shadows:shadows.toml visibility:visibility.json teaset:teaset.toml curves:curves.toml; do
        name=${s%%:*}; file=${s#*:}
        printf '[[scenes]]\nname = "%s-%s"\nscene = "%s/scenes/%s"\ngolden = "%s/tests/golden/suite/%s.png"\n' \
            "$name" "$copy" "$PWD" "$file" "$PWD" "$name" >> "$suite"
    done
done

# table ITEMS WHAT OUT-PREFIX COMMAND: runs `COMMAND OUT I/N` for 1, 2 and 4 shards at once,
# merges each, and prints a row each: wall time, ITEMS per minute, speed-up over one shard.
table() {
    local items=$1 what=$2 prefix=$3
    shift 3
    echo "| shards | wall s | $what per minute | speed-up |"
    echo "|---|---|---|---|"
    local base="" n i start end wall out
    for n in 1 2 4; do
        out="$prefix-$n"
        start=$(date +%s.%N)
        for i in $(seq 0 $((n - 1))); do
            "$@" "$out" "$i/$n" > /dev/null 2>&1 &
        done
        wait
        end=$(date +%s.%N)
        ./target/release/ashlar merge "$out" > /dev/null
        wall=$(awk "BEGIN { print $end - $start }")
        base=${base:-$wall}
        awk -v n="$n" -v w="$wall" -v b="$base" -v k="$items" 'BEGIN { printf "| %d | %.1f | %.1f | %.2f |\n", n, w, k * 60 / w, b / w }'
    done
}

harness() { ./target/release/ashlar harness "$suite" --out "$1" --shard "$2"; }
frames() { ./target/release/ashlar render scenes/showcase.toml --frames 24 -o "$1/f-##.png" --shard "$2"; }

table 20 scenes "$dir/out" harness
echo
table 24 frames "$dir/frames" frames
