#!/usr/bin/env bash
# Needs the peers built first (Pinocchio C++ and CasADi-generated C from their PyPI wheels, outside this
# repository, in /tmp/peers-build), a
# release build of the benches (cargo bench -p gendyn-benches --no-run) and one with
# RUSTFLAGS="-C target-cpu=native" CARGO_TARGET_DIR=/tmp/native-target. Paths below are those defaults.
# Interleaved rounds: CasADi C, Pinocchio C++, gendyn (criterion, default and native targets).
DEF=$(ls -t /work/main/target/release/deps/dynamics-* | grep -v '\.d$' | head -1)
NAT=$(ls -t /tmp/native-target/release/deps/dynamics-* | grep -v '\.d$' | head -1)
for round in ${ROUNDS:-1 2 3 4 5}; do
  echo "=== round $round $(date -u +%T)"
  /tmp/peers-build/codegen/panda_arm/bench_casadi_codegen 7 7 | grep -E "^(M|h) " | sed 's/^/casadi /'
  /tmp/peers-build/bench_pinocchio panda=/tmp/peers-build/models/panda.txt | grep -E "crba|rnea|aba" | sed 's/^/pinocchio /'
  for b in "$DEF default" "$NAT native"; do
    set -- $b
    (cd /work/main/benches && $1 --bench "panda/(generated|generic)/(M|h|rnea|aba)$" --warm-up-time 0.3 --measurement-time 1 2>/dev/null | grep -E "time:" -B1 | grep -v "^--" | paste - - | awk -v t=$2 '{print "gendyn-" t, $1, $4, $5, $6}')
  done
done
