#!/usr/bin/env bash
# The Pinocchio peer of `panda_pose/rg`, beside ours, in interleaved pinned pairs
# (benches/README.md, "The step against its peers"). Not in CI. One command from the
# repository root:
#
#   bash benches/pinocchio/run.sh [PAIRS]
#
# It makes target/python-pin-4.1.0 (PyPI's `pin` 4.1.0 and `cmeel-eigen` 3.4.1: Pinocchio's
# and Eigen's headers and libraries, no system package), builds rg_step.cpp against it with
# -O3 and the definitions Pinocchio's CMake package gives its users (without -march=native:
# the wheel's library is built for baseline x86-64, and Eigen's layouts must match it; with it
# the peer crashed), and runs it and `cargo bench --bench steps -- --cpu 1 panda_pose` in turn,
# PAIRS times (default 3), both pinned to core 1.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/python-pin-4.1.0
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "pin==4.1.0" "cmeel-eigen==3.4.1"
fi
prefix=$("$venv/bin/python" -c 'import cmeel, sys; sys.stdout.write(cmeel.__path__[0] + ".prefix")' 2>/dev/null ||
  ls -d "$venv"/lib/python3*/site-packages/cmeel.prefix)
g++ -O3 -DNDEBUG -std=c++17 benches/pinocchio/rg_step.cpp -o target/pinocchio_rg_step \
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION \
  -I"$prefix/include" -I"$prefix/include/eigen3" -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" \
  -lpinocchio_default
for _ in $(seq "${1:-3}"); do
  taskset -c 1 target/pinocchio_rg_step
  cargo bench -q --bench steps -- --cpu 1 --method rg panda_pose
done
