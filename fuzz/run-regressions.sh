#!/usr/bin/env bash
# Replays every regression input: each file under fuzz/regressions/<target>/
# runs once through its target. Prints one line per input and a total; exits
# non-zero when any input still crashes. Usage: fuzz/run-regressions.sh
# (SANITIZER=address to build with AddressSanitizer).
set -uo pipefail
fuzz="$(cd "$(dirname "$0")" && pwd)"
cd "$fuzz"
export RUSTC_BOOTSTRAP=1
sanitizer="${SANITIZER:-none}"
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
passed=0
failed=0
for dir in regressions/*/; do
    [ -d "$dir" ] || continue
    target="$(basename "$dir")"
    mapfile -t inputs < <(find "$dir" -type f ! -name '*.md' | sort)
    [ "${#inputs[@]}" -gt 0 ] || continue
    nice -n 19 cargo fuzz build -a -s "$sanitizer" "$target" || { echo "$target: build failed"; failed=$((failed + 1)); continue; }
    for input in "${inputs[@]}"; do
        if nice -n 19 cargo fuzz run -a -s "$sanitizer" "$target" "$input" -- -runs=1 > "$log" 2>&1; then
            echo "ok     $input"
            passed=$((passed + 1))
        else
            echo "CRASH  $input"
            grep -m1 -E "panicked at|ERROR: libFuzzer|ERROR: AddressSanitizer" "$log" | sed 's/^/       /'
            grep -m1 -A1 "panicked at" "$log" | tail -1 | sed 's/^/       /'
            failed=$((failed + 1))
        fi
    done
done
echo "regressions: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
