#!/usr/bin/env bash
# The generated crate's build time and module sizes (docs/speed.md, "Build time and module
# size"): build once (dependencies), clean udq-generated alone, time its rebuild, list the
# generated modules. Usage: benches/build_time.sh [release|dev] [TARGET_DIR]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
profile=${1:-release}
export CARGO_TARGET_DIR=${2:-target/build-time}
flag=()
[ "$profile" = release ] && flag=(--release)
cargo build -q "${flag[@]}" -p udq-generated
cargo clean -q "${flag[@]}" -p udq-generated
/usr/bin/time -f "udq-generated ($profile): %e s wall, %U s user" cargo build -q "${flag[@]}" -p udq-generated
dir=$CARGO_TARGET_DIR/$([ "$profile" = release ] && echo release || echo debug)/build
ls -l "$dir"/udq-generated-*/out/*.rs | awk '{print $5, $9}'
