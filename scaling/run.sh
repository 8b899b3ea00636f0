#!/usr/bin/env bash
# How generated code scales (README, "How it scales"): for the synthetic 6-, 12-, 24- and
# 48-joint chains of build.rs, generation time and module size (from the build), the
# compile time of each module alone (rustc -O, against the built udq-runtime), and the
# criterion time of rnea, mass_matrix and aba on both paths. Writes scaling/results.tsv.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
export RUSTFLAGS="${RUSTFLAGS:--C target-cpu=native}"
cargo build --release --benches
out=$(ls -td target/release/build/udq-scaling-*/out | head -1)
deps=target/release/deps
rt=$(ls -t $deps/libudq_runtime-*.rlib | head -1)
: > /tmp/udq-scaling-compile.tsv
for n in 6 12 24 48; do
  start=$(date +%s.%N)
  rustc --edition 2021 --crate-type lib --crate-name chain$n -C opt-level=3 $RUSTFLAGS \
    --extern udq_runtime="$rt" -L dependency=$deps -A warnings \
    -o /tmp/udq-scaling-chain$n.rlib "$out/chain$n.rs"
  end=$(date +%s.%N)
  echo -e "chain$n\t$(python3 -c "print(f'{$end-$start:.2f}')")" >> /tmp/udq-scaling-compile.tsv
done
cargo bench --bench scaling -- 'scaling/' > /tmp/udq-scaling-bench.txt 2>&1
python3 - "$out/stats.tsv" <<'PY'
import json, glob, os, sys
stats = {l.split('\t')[0]: l.rstrip('\n').split('\t') for l in open(sys.argv[1]).readlines()[1:]}
comp = dict(l.rstrip('\n').split('\t') for l in open('/tmp/udq-scaling-compile.tsv'))
med = {}
for f in glob.glob('target/criterion/**/new/estimates.json', recursive=True):
    b = json.load(open(os.path.join(os.path.dirname(f), 'benchmark.json')))
    med[b['full_id']] = json.load(open(f))['median']['point_estimate']
cols = ['joints', 'generation_s', 'compile_s', 'module_kB', 'module_lines']
fns = ['rnea', 'mass_matrix', 'aba']
head = cols + [f'{f}_{p}_ns' for f in fns for p in ('generated', 'generic')]
rows = []
for name in ['chain6', 'chain12', 'chain24', 'chain48']:
    s = stats[name]
    r = [s[1], s[2], comp[name], f'{int(s[3])/1000:.0f}', s[4]]
    r += [f"{med.get(f'scaling/{f}/{name}/{p}', float('nan')):.0f}" for f in fns for p in ('generated', 'generic')]
    rows.append([name] + r)
with open('results.tsv', 'w') as o:
    o.write('chain\t' + '\t'.join(head) + '\n')
    for r in rows:
        o.write('\t'.join(r) + '\n')
print(open('results.tsv').read())
PY
