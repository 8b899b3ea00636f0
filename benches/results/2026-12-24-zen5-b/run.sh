# The round set of 2026-12-24-zen5-b: NATIVE_NEW / DEFAULT_NEW are the batch bench binaries
# at 500ba3d (native and default flags), DEFAULT_OLD the default-flags one at 8b2b7ce.
O=(--bench --noplot --warm-up-time 1 --measurement-time 2 --output-format bencher)
for r in 1 2 3; do
  "$NATIVE_NEW" "${O[@]}" 'baxter_right' > native-batch-$r.txt 2>&1
  "$DEFAULT_NEW" "${O[@]}" 'baxter_right/generated' > default-batch-$r.txt 2>&1
  "$DEFAULT_OLD" "${O[@]}" 'baxter_right/generated' > old-default-batch-$r.txt 2>&1
done
