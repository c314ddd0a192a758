#!/usr/bin/env bash
# gendyn's TOPP against toppra's own C++ library (Seidel solver) on the same problems: the
# Panda problems of tests/reference/topp.json (the toppra reference problem and its variants),
# like with like — fixed uniform grid of $GRID stages, collocation, the same not-a-knot cubic
# spline (handed to toppra C++ as its piecewise-polynomial coefficients, since toppra C++ has
# no not-a-knot spline), URDF velocity and torque limits, rest to rest. Rounds interleave the
# two; each prints both durations, both median solve times and their ratio.
#
# Needs, outside this repository: the peer kit's toppra C++ bench
# ($PEERS_BUILD/toppra-cpp/bench_toppra_cpp, built by its toppra-cpp/build.sh against
# Pinocchio 4 from the pin wheel) with the Pinocchio text model $PEERS_BUILD/models/panda.txt
# (its export_models.py), and a Python with scipy ($PY, the peers' venv). Here: a release CLI
# (cargo build --release -p gendyn-cli).
#
#   ROUNDS=3 PROBLEMS="0 1" bash benches/scripts/topp_vs_toppra_cpp.sh
#   ROBOT="--urdf robots/urdf/panda.urdf" bash benches/scripts/topp_vs_toppra_cpp.sh   # generic path
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
GENDYN=${GENDYN:-$HERE/../../target/release/gendyn}
PEERS_BUILD=${PEERS_BUILD:-/tmp/peers-build}
PY=${PY:-/tmp/peers-venv/bin/python}
REFERENCE=${REFERENCE:-$HERE/../../tests/reference/topp.json}
PROBLEMS=${PROBLEMS:-0}
ROUNDS=${ROUNDS:-3}
GRID=${GRID:-1000}
RUNS=${RUNS:-15}
ROBOT=${ROBOT:---robot panda}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Each problem twice: gendyn's problem file (JSON) and toppra C++'s text problem (segment
# count, breakpoints, then per segment the cubic's coefficients highest power first, one row
# per power with one column per joint, then the velocity and torque limits).
"$PY" - "$REFERENCE" "$work" $PROBLEMS <<'EOF'
import json, sys
from scipy.interpolate import CubicSpline
ref = json.load(open(sys.argv[1]))
for index in sys.argv[3:]:
    p = ref["problems"][int(index)]["problem"]
    json.dump(p, open(f"{sys.argv[2]}/p{index}.json", "w"))
    spline = CubicSpline(p["ss_waypoints"], p["waypoints"], bc_type="not-a-knot")
    c = spline.c
    lines = [f"{c.shape[2]} {c.shape[1]}", " ".join(repr(float(x)) for x in spline.x)]
    for segment in range(c.shape[1]):
        for power in range(4):
            lines.append(" ".join(repr(float(x)) for x in c[power, segment, :]))
    lines.append(" ".join(repr(float(x)) for x in p["velocity_limit"]))
    lines.append(" ".join(repr(float(x)) for x in p["torque_limit"]))
    open(f"{sys.argv[2]}/p{index}.txt", "w").write("\n".join(lines) + "\n")
EOF

field() { "$PY" -c "import json, sys; r = json.load(sys.stdin); print(r['$1'])"; }
for round in $(seq 1 "$ROUNDS"); do
  for p in $PROBLEMS; do
    # shellcheck disable=SC2086 # ROBOT is two words
    g=$("$GENDYN" topp $ROBOT --problem "$work/p$p.json" --fixed-grid --grid "$GRID" \
          --discretisation collocation --repeat "$RUNS" --json)
    t=$("$PEERS_BUILD/toppra-cpp/bench_toppra_cpp" "$PEERS_BUILD/models/panda.txt" \
          "$work/p$p.txt" "$GRID" "$RUNS")
    gd=$(echo "$g" | field duration); gs=$(echo "$g" | field solve_seconds)
    td=$(echo "$t" | field duration_s); ts=$(echo "$t" | field median_wall_s)
    "$PY" -c "print(f'round $round problem $p: duration gendyn {$gd:.9f} s, toppra C++ {$td:.9f} s (|Δ| {abs($gd - $td):.1e}); solve gendyn {$gs * 1e3:.3f} ms, toppra C++ {$ts * 1e3:.3f} ms: {$ts / $gs:.1f}× faster')"
  done
done
