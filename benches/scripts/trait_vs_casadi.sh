#!/usr/bin/env bash
# Interleaved rounds of `gendyn bench --robot panda` (generated kernels through the
# slice-based Dynamics trait) and the CasADi-generated C bench, with the per-round ratio.
# Needs the CasADi peer built first (outside this repository, in /tmp/peers-build) and a
# release build of the CLI (cargo build --release -p gendyn-cli).
GENDYN=${GENDYN:-$(dirname "$0")/../../target/release/gendyn}
CASADI=${CASADI:-/tmp/peers-build/codegen/panda_arm/bench_casadi_codegen}
for round in ${ROUNDS:-1 2 3 4 5 6}; do
  g=$("$GENDYN" bench --robot panda | awk '$1=="M"{m=$2} $1=="h"{h=$2} END{print m, h}')
  c=$("$CASADI" 7 7 | awk '$1=="M_cse"{m=$2} $1=="h_cse"{h=$2} END{print m, h}')
  echo "$g $c" | awk -v r="$round" '{printf "round %s: gendyn M %s h %s ns | casadi M %s h %s ns | ratio M %.2f h %.2f\n", r, $1, $2, $3, $4, $1/$3, $2/$4}'
done
