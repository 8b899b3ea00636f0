#!/usr/bin/env bash
# benches/rounds.sh OUT [ROUNDS]: a sitting in alternated rounds. Builds the two bench
# binaries (native flags, default flags) for the manifest in UDQ_ROBOTS (default: the
# bundled one), then ROUNDS times: ../shared/peers/run.sh, the native kinodynamics and
# batch benches, the default-flags ones; the peers once more at the end. Writes criterion's
# median per id and round (bencher format) and the peers' JSON into OUT; read them with
# benches/rounds_tables.py OUT (each id's minimum over the rounds, against the peers' minimum
# over their runs). Nothing else may run on the machine meanwhile.
set -eu
OUT=$1
R=${2:-3}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
NT=${NATIVE_TARGET:-$ROOT/target/bench-native}
DT=${DEFAULT_TARGET:-$ROOT/target/bench-default}
PEERS=${PEERS:-$ROOT/../shared/peers/run.sh}
mkdir -p "$OUT"
cd "$ROOT"
RUSTFLAGS="-C target-cpu=native" CARGO_TARGET_DIR=$NT cargo bench -q --no-run
CARGO_TARGET_DIR=$DT cargo bench -q --no-run
newest() { ls -t "$1"/release/deps/"$2"-* | grep -v '\.d$' | head -1; }
KDN=$(newest "$NT" kinodynamics)
BAN=$(newest "$NT" batch)
KDD=$(newest "$DT" kinodynamics)
BAD=$(newest "$DT" batch)
F='^(rnea|mass_matrix|aba|mass_matrix_inverse|rnea_derivatives|aba_derivatives|kinematics|fk)/|^control_tick/[a-z0-9_]+/(generated|generic)/coupled$'
O=(--bench --noplot --warm-up-time 1 --measurement-time 2 --output-format bencher)
for r in $(seq "$R"); do
    PEERS_SKIP_SETUP=${PEERS_SKIP_SETUP:-1} bash "$PEERS" > "$OUT/peers-$r.json" 2> "$OUT/peers-$r.log"
    "$KDN" "${O[@]}" "$F" > "$OUT/native-kd-$r.txt" 2>&1
    "$BAN" "${O[@]}" 'baxter_right' > "$OUT/native-batch-$r.txt" 2>&1
    "$KDD" "${O[@]}" "$F" > "$OUT/default-kd-$r.txt" 2>&1
    "$BAD" "${O[@]}" 'baxter_right/generated' > "$OUT/default-batch-$r.txt" 2>&1
done
PEERS_SKIP_SETUP=${PEERS_SKIP_SETUP:-1} bash "$PEERS" > "$OUT/peers-$((R + 1)).json" 2> "$OUT/peers-$((R + 1)).log"
