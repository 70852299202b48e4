#!/usr/bin/env bash
# Side by side on the same matrices and tolerance (1e-10): eigenquad (full k = 60, band 60)
# against scipy's ARPACK shift-invert eigsh(L, 60, M, sigma) — the issue-3 performance check.
#   bench/compare_arpack.sh [RUNS] [INPUT...]     (inputs: mesh files or gen:... names)
# Prints the JSON lines of both and a summary with the speed-up ratios (medians of RUNS).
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
for input in "${inputs[@]}"; do
  ours=$(build/native/bench/eq_bench_eigs --runs "$runs" --k 60 --band 60 --export "$dir" "$input")
  echo "$ours"
  name=$(echo "$ours" | head -1 | python3 -c 'import json,sys; print(json.loads(sys.stdin.readline())["input"])')
  theirs=$(/usr/bin/python3 bench/arpack_compare.py "$dir" "$name" --k 60 --runs "$runs")
  echo "$theirs"
  python3 - "$ours" "$theirs" <<'PY'
import json, sys
ours = [json.loads(l) for l in sys.argv[1].splitlines()]
arpack = json.loads(sys.argv[2])
full = next(d for d in ours if d["mode"] == "full")
band = next(d for d in ours if d["mode"] == "band")
print(json.dumps({"summary": full["input"], "vertices": full["vertices"], "arpack_k60_s": round(arpack["solve_s"], 3),
                  "eigenquad_k60_s": round(full["solve_s"], 3), "eigenquad_band60_s": round(band["solve_s"], 3),
                  "speedup_k60": round(arpack["solve_s"] / full["solve_s"], 2),
                  "speedup_band60_vs_arpack_k60": round(arpack["solve_s"] / band["solve_s"], 2),
                  "max_residual_ours": max(full["max_residual"], band["max_residual"]),
                  "max_residual_arpack": arpack["max_residual"]}))
PY
done
