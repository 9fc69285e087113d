#!/usr/bin/env bash
# Times Pinocchio's C++ algorithms (RNEA, h, g, CRBA, ABA, joint Jacobians, a frame Jacobian,
# forward kinematics, COM and its Jacobian) on pfc's built-in humanoid with a free-flyer root,
# and on IIT's CoMan when ../shared/robots/coman/ is present: the baseline for the Rust crate.
#
#   scripts/bench_pinocchio.sh            # builds, runs, writes scripts/bench_pinocchio/result.json
#
# Needs no system package beyond g++: it compiles scripts/bench_pinocchio/bench.cpp against the
# headers and shared libraries inside the PyPI wheels (`pip install pin cmeel-eigen
# cmeel-urdfdom-headers`; all under site-packages/cmeel.prefix/), in two variants, both with
#   g++ -std=c++17 -O3 -DNDEBUG
# - "headers": the algorithms compiled here from Pinocchio's headers with these flags (no
#   -march=native: the wheel's libraries are built for generic x86-64, and AVX-512 would change
#   Eigen's alignment and so the layout of the Model handed over by the wheel's URDF parser);
# - "wheel_library": with -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION, so that the algorithms are the
#   precompiled ones in the wheel's libpinocchio_default.so (what a Pinocchio user links against).
# Only the URDF parser comes from the wheel in the first variant. Times are the median over
# batches of the mean time per call over 100 random states (see bench.cpp).
set -euo pipefail
cd "$(dirname "$0")/.."
PREFIX=$(python3 -c 'import site, os; print(next(os.path.join(p, "cmeel.prefix") for p in site.getsitepackages() if os.path.isdir(os.path.join(p, "cmeel.prefix"))))')
for h in eigen3/Eigen/Core urdfdom_headers/urdf_model/model.h pinocchio/algorithm/rnea.hpp; do
  [ -e "$PREFIX/include/$h" ] || { echo "missing $PREFIX/include/$h: pip install pin cmeel-eigen cmeel-urdfdom-headers" >&2; exit 1; }
done
OUT=target/bench_pinocchio
mkdir -p "$OUT"
DEFS="-DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12"
INCS="-I$PREFIX/include -I$PREFIX/include/eigen3 -I$PREFIX/include/urdfdom_headers -I$PREFIX/include/urdfdom"
LIBS="-L$PREFIX/lib -Wl,-rpath,$PREFIX/lib -lpinocchio_parsers -lpinocchio_default -lurdfdom_model -lboost_filesystem -lboost_serialization"

ROBOTS=(dynamics/models/coman23.urdf)
[ -f ../shared/robots/coman/coman_no_forearms.urdf ] && ROBOTS+=(../shared/robots/coman/coman_no_forearms.urdf)

FLAGS="-O3 -DNDEBUG"
declare -A EXTRA=([headers]="" [wheel_library]="-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION")
{
  echo "{\"generator\": \"scripts/bench_pinocchio.sh\", \"pinocchio_version\": \"$(python3 -c 'import pinocchio; print(pinocchio.__version__)')\","
  echo " \"compiler\": \"$(g++ --version | head -1)\", \"cpu\": \"$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')\", \"cores\": $(nproc),"
  first=1
  for variant in headers wheel_library; do
    echo "building $variant: g++ -std=c++17 $FLAGS ${EXTRA[$variant]}" >&2
    # shellcheck disable=SC2086
    g++ -std=c++17 $FLAGS ${EXTRA[$variant]} $DEFS $INCS scripts/bench_pinocchio/bench.cpp -o "$OUT/bench_$variant" $LIBS
    [ $first = 1 ] || echo ","
    first=0
    echo " \"$variant\": {\"flags\": \"g++ -std=c++17 $FLAGS ${EXTRA[$variant]}\", \"results\": ["
    sep=""
    for r in "${ROBOTS[@]}"; do
      echo "running $variant on $r" >&2
      printf '%s' "$sep"
      "$OUT/bench_$variant" "$r" 100 2000
      sep=","
    done
    echo " ]}"
  done
  echo "}"
} > "$OUT/result.json"
python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); json.dump(d, open(sys.argv[2], "w"), indent=1); print(json.dumps({v: {r["robot"]: r["us_per_call"] for r in d[v]["results"]} for v in ("headers", "wheel_library")}, indent=1))' \
  "$OUT/result.json" scripts/bench_pinocchio/result.json
echo "wrote scripts/bench_pinocchio/result.json" >&2
