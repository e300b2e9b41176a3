#!/bin/bash
# Before/after timing of two bomi-bench binaries, alternated so that both see the same
# machine: fits at 20k x 15/27 x 6 and 1M x 27 x 6, eval::compare on the grid tables,
# and reading the 20k table. Needs the tables of `bench/compare_sklearn.py` (bench/out).
#
#   bench/ab.sh OLD_BOMI_BENCH NEW_BOMI_BENCH [ROUNDS]
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 OLD_BOMI_BENCH NEW_BOMI_BENCH [ROUNDS]" >&2; exit 2; }
cd "$(dirname "$0")/.."
tables=bench/out/tables
grid=$(ls $tables/grid*.tsv | grep -v noisy)
methods=least-squares,synergy,synergy-reduced,ridge,lasso,pcr,ranked
for _ in $(seq "${3:-2}"); do
  for b in "$1" "$2"; do
    for p in 15 27; do
      "$b" fit $tables/fit_n20000_p${p}_d6.tsv --methods $methods --repeats 41 | python3 -c \
        "import json,sys; r=json.load(sys.stdin); print('$b n20000 p$p', ' '.join('%s %.3f ms' % (f['method'], f['median_s']*1e3) for f in r['fits']))"
    done
    "$b" fit $tables/fit_n1000000_p27_d6.tsv --methods least-squares,synergy --repeats 5 | python3 -c \
      "import json,sys; r=json.load(sys.stdin); print('$b n1M p27', ' '.join('%s %.1f ms' % (f['method'], f['median_s']*1e3) for f in r['fits']), 'read %.2f s' % r['read_s'])"
    # shellcheck disable=SC2086
    "$b" compare $grid --repeats 3 | python3 -c \
      "import json,sys; r=json.load(sys.stdin); print('$b compare, grid tables: %.3f s' % r['median_s'])"
    "$b" read table $tables/fit_n20000_p15_d6.tsv --repeats 20 | python3 -c \
      "import json,sys; r=json.load(sys.stdin); print('$b read 20k x 15 table: %.1f ms' % (r['median_s']*1e3))"
  done
done
