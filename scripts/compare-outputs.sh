#!/usr/bin/env bash
# Byte-compares what an optimisation must not change: `vsb run --json` of every mission in
# missions/ (incl. missions/flights/ and missions/peers/) and `vsb montecarlo -n N --csv` at 1 and 2 threads.
#
#   scripts/compare-outputs.sh save DIR [N]    # write the outputs of target/release/vsb to DIR
#   scripts/compare-outputs.sh check DIR [N]   # rebuild, write them again and diff against DIR
#
# N defaults to 2000. `save` on the commit before a change, `check` after it.
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:?usage: compare-outputs.sh save|check DIR [N]}"
dir="${2:?usage: compare-outputs.sh save|check DIR [N]}"
n="${3:-2000}"
cargo build --release --quiet --bin vsb
exe=target/release/vsb
out="$dir"
if [ "$mode" = check ]; then out="$(mktemp -d)"; trap 'rm -rf "$out"' EXIT; fi
mkdir -p "$out"
for f in missions/*.toml missions/flights/*.toml missions/peers/*.toml; do
  name="$(echo "$f" | tr / _)"
  # A file that is not a flyable mission (e.g. a flight list) records its error instead.
  "$exe" run "$f" --json >"$out/run.$name.json" 2>"$out/run.$name.err" || echo "exit $?" >>"$out/run.$name.err"
done
for t in 1 2; do
  "$exe" montecarlo missions/vsb30-3.toml -n "$n" --threads "$t" --csv "$out/mc.t$t.csv" >/dev/null
  "$exe" montecarlo missions/vsb30-3.toml -n 200 --guided --threads "$t" --csv "$out/mcg.t$t.csv" >/dev/null
done
if [ "$mode" = check ]; then
  if diff -r -q "$dir" "$out"; then echo "identical: $(ls "$out" | wc -l) files"; else echo "DIFFERENT" >&2; exit 1; fi
fi
