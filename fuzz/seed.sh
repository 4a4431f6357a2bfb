#!/usr/bin/env bash
# Seeds fuzz/corpus/<target>/ from the repository's programs, run files,
# placements, scenarios and profiles (scenes shrunk so the scenario target
# does not skip them), plus a few hand-made images and profiles. The corpus
# folders are not tracked; run this before fuzzing. Usage: fuzz/seed.sh
set -euo pipefail
fuzz="$(cd "$(dirname "$0")" && pwd)"
repo="$(dirname "$fuzz")"
corpus="$fuzz/corpus"

put() { # put TARGET FILE...: copy files into a target's corpus, named by path
    local target=$1
    shift
    mkdir -p "$corpus/$target"
    for f in "$@"; do
        cp "$f" "$corpus/$target/seed-$(echo "${f#"$repo"/}" | tr '/' '_')"
    done
}

hexfile() { # hexfile HEX OUT: write the bytes HEX spells to OUT
    printf '%b' "$(echo "$1" | sed 's/../\\x&/g')" > "$2"
}

mapfile -t programs < <(find "$repo/programs" -name '*.fs' | sort)
put asm "${programs[@]}"
put disasm_roundtrip "${programs[@]}"
put one_core "${programs[@]}"
put grid2x2 "${programs[@]}"

put runfile "$repo/scenarios/demo/run.json"
sed 's/"s40c18"/"quad.json"/' "$repo/scenarios/demo/run.json" > "$corpus/runfile/seed-run-quad.json"
sed 's/"s40c18"/"s40c18-db001"/' "$repo/scenarios/demo/run.json" > "$corpus/runfile/seed-run-db001.json"

mapfile -t placements < <(find "$repo/scenarios" -name 'placement*.json' | sort)
put placement "${placements[@]}"
put board "$repo"/scenarios/stereo/board-*.json

mkdir -p "$corpus/scenario"
for f in "$repo"/scenarios/stereo/*.json; do
    case "$(basename "$f")" in placement*) continue ;; esac
    out="$corpus/scenario/seed-$(basename "$f")"
    if grep -q '"kind": "oa"' "$f"; then
        sed 's/"height": 288/"height": 8/' "$f" > "$out"
    else
        sed 's/"width": 384/"width": 24/; s/"height": 288/"height": 4/' "$f" > "$out"
    fi
    sed -i 's#"dir": "[^"]*"#"dir": "."#; s/"tsukuba_l.pgm"/"left.pgm"/; s/"tsukuba_r.pgm"/"right.pgm"/;
            s/"tsukuba_gt_x16.pgm"/"gt.pgm"/; s/"tsukuba_nonocc.pgm"/"mask.pgm"/; s/"tsukuba_ref_sad3_d16.pgm"/"ref.pgm"/' "$out"
done

put profile "$repo"/sim/engine/profiles/*.json
cat > "$corpus/profile/seed-quad.json" <<'JSON'
{ "version": 1, "name": "quad", "grid": { "columns": 2, "rows": 2 }, "io-cores": [0, 1, 2, 3],
  "serdes-cores": [1], "step-ps": 1600, "max-power-mw": 18.0,
  "classes": { "alu": { "ps": 1500, "fj": 7000 }, "memory": { "ps": 5100, "fj": 20000 },
               "control": { "ps": 5100, "fj": 20000 }, "unext": { "ps": 2400, "fj": 9000 } },
  "suspended-nw": 100.0 }
JSON

mkdir -p "$corpus/image"
printf 'P5\n3 2\n255\n\x00\x10\x20\x30\x40\x50' > "$corpus/image/seed-p5.pgm"
printf 'P2\n2 2\n15\n0 5\n10 15\n' > "$corpus/image/seed-p2.pgm"
printf 'P5\n2 1\n65535\n\x01\x00\xff\xff' > "$corpus/image/seed-p5-16bit.pgm"
hexfile 89504e470d0a1a0a0000000d494844520000000200000002080000000057dd52f80000000e49444154789c63606860f82f00000414019021a001100000000049454e44ae426082 "$corpus/image/seed-gray.png"
hexfile 89504e470d0a1a0a0000000d49484452000000020000000108020000007b40e8dd0000000f49444154789c63f8cfc0c0f09f010007ff01ff017f89a70000000049454e44ae426082 "$corpus/image/seed-rgb.png"

for d in "$corpus"/*/; do
    echo "$(basename "$d"): $(find "$d" -type f | wc -l) files"
done
