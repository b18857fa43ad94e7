#!/usr/bin/env bash
# Coverage-guided fuzzing of every target in fuzz/ (cargo-fuzz, libFuzzer, the nightly
# toolchain), SECONDS each (default 60), from the seed corpora in fuzz/corpus/ into a working
# corpus under fuzz/target/corpus/ (the committed seeds stay as they are); the targets named
# after SECONDS, or all. Prints each
# target's executions per second, coverage and corpus size. A crash stops its target and
# leaves the input in fuzz/artifacts/TARGET/: fix it, then copy the input into
# fuzz/regressions/TARGET/, which tests/fuzz.rs replays on stable in every CI run.
# FUZZ_UPDATE_FOUND=1 also merges each working corpus, minimized, into fuzz/found/TARGET/,
# which CI replays too.
set -uo pipefail
cd "$(dirname "$0")/../fuzz"
seconds=${1:-60}
shift || true
targets=${*:-scene_toml scene_json obj patches texture suite}
command -v cargo-fuzz > /dev/null || cargo install cargo-fuzz --locked
echo "| target | runs | exec/s | cov (edges) | ft (features) | corpus | peak RSS | result |"
echo "|---|---|---|---|---|---|---|---|"
status=0
for t in $targets; do
    work="target/corpus/$t"
    mkdir -p "$work"
    log="target/fuzz-$t.log"
    cargo +nightly fuzz run -O "$t" "$work" "corpus/$t" -- -max_total_time="$seconds" -rss_limit_mb=2048 \
        -timeout=10 -max_len=65536 -print_final_stats=1 > "$log" 2>&1
    code=$?
    done_line=$(grep -E "^#[0-9]+[[:space:]]+DONE" "$log" | tail -1)
    runs=$(grep -E "^stat::number_of_executed_units" "$log" | awk '{print $2}')
    eps=$(grep -E "^stat::average_exec_per_sec" "$log" | awk '{print $2}')
    rss=$(grep -E "^stat::peak_rss_mb" "$log" | awk '{print $2}')
    cov=$(echo "$done_line" | sed -nE 's/.*cov: ([0-9]+).*/\1/p')
    ft=$(echo "$done_line" | sed -nE 's/.*ft: ([0-9]+).*/\1/p')
    corp=$(echo "$done_line" | sed -nE 's/.*corp: ([0-9]+\/[0-9A-Za-z]+).*/\1/p')
    result=ok
    if [ "$code" -ne 0 ]; then result="crash, see $log"; status=1; fi
    echo "| $t | ${runs:-?} | ${eps:-?} | ${cov:-?} | ${ft:-?} | ${corp:-?} | ${rss:-?} MB | $result |"
    if [ "${FUZZ_UPDATE_FOUND:-0}" = 1 ] && [ "$code" -eq 0 ]; then
        # The working corpus minimized (a set covering the same features) into found/, which
        # tests/fuzz.rs replays in every CI run.
        mkdir -p "found/$t"
        "target/x86_64-unknown-linux-gnu/release/$t" -set_cover_merge=1 "found/$t" "$work" > "target/found-$t.log" 2>&1
    fi
done
exit $status
