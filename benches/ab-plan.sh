#!/usr/bin/env bash
# Compare mmplan binaries on one job (optimized planner) in alternating runs with 1 and 2 threads (the host's speed
# drifts; alternating and taking the fastest of N cancels most of it).
# Usage: benches/ab-plan.sh JOB N BINARY...   e.g. benches/ab-plan.sh examples/thesis-case6.json 5 /tmp/a /tmp/b
# Prints per binary: the plan's optimization.wall_time_s and stage1_wall_time_s (fastest of N)
# on 1 / 2 threads, the speed-ups, and the set of energies seen.
set -euo pipefail
job=$1 n=$2
shift 2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for _ in $(seq "$n"); do
  for bin in "$@"; do
    for t in 1 2; do
      RAYON_NUM_THREADS=$t "$bin" plan "$job" --planner optimized -o "$out/plan.json" >/dev/null 2>&1 || true
      python3 - "$out/plan.json" "$bin" "$t" >>"$out/runs.txt" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); o = d["optimization"]; e = d["energy"]
print(sys.argv[2], sys.argv[3], o["wall_time_s"], o["stage1_wall_time_s"], e["arm_j"] + e["platform_j"])
PY
    done
  done
done
python3 - "$out/runs.txt" "$@" <<'PY'
import sys, collections
runs = collections.defaultdict(list)
for line in open(sys.argv[1]):
    b, t, w, s, e = line.split()
    runs[(b, int(t))].append((float(w), float(s), float(e)))
for b in sys.argv[2:]:
    w1, w2 = (min(r[0] for r in runs[(b, t)]) for t in (1, 2))
    s1, s2 = (min(r[1] for r in runs[(b, t)]) for t in (1, 2))
    energies = sorted({round(r[2], 6) for t in (1, 2) for r in runs[(b, t)]})
    print(f"{b}: plan {w1:.3f} / {w2:.3f} s ({w1 / w2:.2f}x), stage 1 {s1:.3f} / {s2:.3f} s "
          f"({s1 / s2:.2f}x), rest {w1 - s1:.3f} / {w2 - s2:.3f} s, energy {energies} J")
PY
