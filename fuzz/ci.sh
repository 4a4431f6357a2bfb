#!/usr/bin/env bash
# CI fuzzing: installs cargo-fuzz if missing, seeds the corpora, fuzzes every
# target for a short while (FUZZ_SECONDS, default 15), then replays the
# regression inputs. Exits non-zero on any crash, hang or failed build.
# Usage: fuzz/ci.sh (SANITIZER=address to build with AddressSanitizer: s40's
# code has no `unsafe`, so it finds what the panics and overflow checks find,
# with fewer inputs a second and a longer build).
set -uo pipefail
fuzz="$(cd "$(dirname "$0")" && pwd)"
cd "$fuzz"
export RUSTC_BOOTSTRAP=1
sanitizer="${SANITIZER:-none}"
seconds="${FUZZ_SECONDS:-15}"
command -v cargo-fuzz > /dev/null || cargo install cargo-fuzz --locked || exit 1
./seed.sh > /dev/null || exit 1
nice -n 19 cargo fuzz build -a -s "$sanitizer" || exit 1
passed=0
failed=0
for target in $(cargo fuzz list); do
    log="$(mktemp)"
    if nice -n 19 cargo fuzz run -a -s "$sanitizer" "$target" "corpus/$target" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 > "$log" 2>&1; then
        echo "ok     $target: $(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | grep -o '[0-9]*$') runs"
        passed=$((passed + 1))
    else
        echo "CRASH  $target"
        grep -E -m3 "panicked at|ERROR: libFuzzer|ERROR: AddressSanitizer|Test unit written to" "$log" | sed 's/^/       /'
        failed=$((failed + 1))
    fi
    rm -f "$log"
done
echo "fuzz: $passed passed, $failed failed"
./run-regressions.sh || failed=$((failed + 1))
[ "$failed" -eq 0 ]
