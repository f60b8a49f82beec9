#!/usr/bin/env bash
# Peak resident memory of long runs: bench/long-run.toml (case 1 for 10,000 min) and a copy cut
# to HORIZONS (default "8 1000 10000" min), for
#   (a) dzctl bench SCENARIO --repeats 1 --warmup 0  (no recording: Discard, no rows at all)
#   (b) the same with --sink metrics                  (every row computed, streamed into metrics)
#   (c) dzctl run SCENARIO --out DIR                  (CSV streamed to disk, plot trace decimated)
# measured with /usr/bin/time -v (Maximum resident set size), or Python's
# resource.getrusage(RUSAGE_CHILDREN) where /usr/bin/time is missing.
# Usage: bash bench/peak_rss.sh        Env: HORIZONS, WORK (scratch folder, default /tmp/dzctl-rss)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
work="${WORK:-/tmp/dzctl-rss}"
horizons="${HORIZONS:-8 1000 10000}"
cargo build --release -p dzctl --quiet
dz="$root/target/release/dzctl"
mkdir -p "$work"

# Runs "$@" and prints "<peak RSS in KiB> <wall seconds>".
peak() {
    if [ -x /usr/bin/time ]; then
        local log="$work/time.log"
        /usr/bin/time -v "$@" >/dev/null 2>"$log"
        local kib wall
        kib=$(sed -n 's/^\s*Maximum resident set size (kbytes): //p' "$log")
        wall=$(sed -n 's/^\s*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$log")
        echo "$kib $wall"
    else
        python3 - "$@" <<'PY'
import resource, subprocess, sys, time
t0 = time.perf_counter()
subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL)
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, f"{time.perf_counter() - t0:.2f}s")
PY
    fi
}

printf '| horizon (min) | rows | (a) no rows: peak RSS | wall | (b) metrics rows: peak RSS | wall | (c) dzctl run: peak RSS | wall | CSV size |\n'
printf '|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n'
for h in $horizons; do
    sc="$work/long-run-$h.toml"
    sed -e "s/^horizon = .*/horizon = $h.0/" -e "s/^name = .*/name = \"long-run-$h\"/" \
        bench/long-run.toml >"$sc"
    read -r a_kib a_wall < <(peak "$dz" bench "$sc" --repeats 1 --warmup 0)
    read -r m_kib m_wall < <(peak "$dz" bench "$sc" --repeats 1 --warmup 0 --sink metrics)
    rm -rf "$work/run-$h"
    read -r b_kib b_wall < <(peak "$dz" run "$sc" --out "$work/run-$h")
    csv="$work/run-$h/timeseries.csv"
    rows=$(($(wc -l <"$csv") - 1))
    size=$(du -h "$csv" | cut -f1)
    rm -f "$csv" # up to several GB
    awk -v h="$h" -v n="$rows" -v a="$a_kib" -v aw="$a_wall" -v m="$m_kib" -v mw="$m_wall" \
        -v b="$b_kib" -v bw="$b_wall" -v sz="$size" 'BEGIN {
            printf "| %s | %s | %.1f MiB | %s | %.1f MiB | %s | %.1f MiB | %s | %s |\n",
            h, n, a / 1024, aw, m / 1024, mw, b / 1024, bw, sz }'
done
