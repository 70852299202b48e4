#!/usr/bin/env bash
# Side by side on the same matrices and tolerance (1e-10): eigenquad (full k = 60, band 60;
# with its default threads, 2 on a two-core machine, and with one) against scipy's ARPACK
# shift-invert eigsh(L, 60, M, sigma), which runs on one core — the issue-3 performance check.
#   bench/compare_arpack.sh [RUNS] [INPUT...]     (inputs: mesh files or gen:... names)
# Prints the JSON lines of both and a summary with the speed-up ratios (medians of RUNS rounds).
# Needs build/native (make cli) and Debian's python3-scipy.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-5}; shift || true
inputs=("$@")
if ((${#inputs[@]} == 0)); then
  # real meshes of 25k-46k vertices (fandisk and cow midpoint-subdivided), then synthetic
  # ones whose symmetry gives exactly multiple eigenvalues, the hard case for Lanczos
  for m in bunny00.off fandisk.off@1 cow.off@2; do
    [[ -f ../shared/meshes/${m%@*} ]] && inputs+=(../shared/meshes/$m)
  done
  inputs+=(gen:torus:200:150 gen:genus:3:22:4)
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
# Rounds alternate the two solvers (one run of each per round), so drift in this shared
# machine's speed (often 1.5x within minutes) hits both alike; medians over the rounds.
for input in "${inputs[@]}"; do
  ours_all=""; one_all=""; theirs_all=""; name=""
  for ((r = 0; r < runs; ++r)); do
    if [[ -z $name ]]; then  # the first round writes the matrices ARPACK reads
      ours=$(build/native/bench/eq_bench_eigs --runs 1 --k 60 --band 60 --export "$dir" "$input")
      name=$(echo "$ours" | head -1 | python3 -c 'import json,sys; print(json.loads(sys.stdin.readline())["input"])')
    else
      ours=$(build/native/bench/eq_bench_eigs --runs 1 --k 60 --band 60 "$input")
    fi
    theirs=$(/usr/bin/python3 bench/arpack_compare.py "$dir" "$name" --k 60 --runs 1)
    one=$(EQ_THREADS=1 build/native/bench/eq_bench_eigs --runs 1 --k 60 --band 60 "$input")
    ours_all+="$ours"$'\n'; theirs_all+="$theirs"$'\n'; one_all+="$one"$'\n'
  done
  echo -n "$ours_all"
  echo -n "$one_all"
  echo -n "$theirs_all"
  python3 - "$ours_all" "$theirs_all" "$one_all" <<'PY'
import json, statistics, sys
ours = [json.loads(l) for l in sys.argv[1].splitlines() if l.strip()]
arpack = [json.loads(l) for l in sys.argv[2].splitlines() if l.strip()]
one = [json.loads(l) for l in sys.argv[3].splitlines() if l.strip()]
pick = lambda ds, mode: [d for d in ds if d["mode"] == mode]
med = lambda ds: statistics.median(d["solve_s"] for d in ds)
a = med(arpack)
f, b = med(pick(ours, "full")), med(pick(ours, "band"))
f1, b1 = med(pick(one, "full")), med(pick(one, "band"))
full = pick(ours, "full")
print(json.dumps({"summary": full[0]["input"], "vertices": full[0]["vertices"], "rounds": len(arpack),
                  "threads": full[0].get("threads", 1), "arpack_k60_s": round(a, 3),
                  "eigenquad_k60_s": round(f, 3), "eigenquad_band60_s": round(b, 3),
                  "eigenquad_k60_1thread_s": round(f1, 3), "eigenquad_band60_1thread_s": round(b1, 3),
                  "speedup_k60": round(a / f, 2), "speedup_band60_vs_arpack_k60": round(a / b, 2),
                  "speedup_k60_1thread": round(a / f1, 2), "speedup_band60_1thread": round(a / b1, 2),
                  "max_residual_ours": max(d["max_residual"] for d in ours + one),
                  "max_residual_arpack": max(d["max_residual"] for d in arpack)}))
PY
done
