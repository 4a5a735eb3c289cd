#!/usr/bin/env bash
# Build the Pinocchio C++ reference benchmark.
#
#   tools/pinocchio-bench/build.sh            # build build/bench (header-instantiated)
#   tools/pinocchio-bench/build.sh --prebuilt # also build build/bench_prebuilt
#
# Installs Pinocchio's C++ library + headers from PyPI (cmeel wheels) into a
# private venv under build/venv (pinned versions), then compiles bench.cpp with
# g++ -O3 -DNDEBUG and the default instruction set (no -march=native).
# Idempotent: the venv and the binaries are only rebuilt when missing/stale.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
BUILD="$HERE/build"
VENV="$BUILD/venv"

# Pinned versions. libpinocchio 4.1.0 is pulled in by pin 4.1.0; cmeel-eigen and
# cmeel-urdfdom-headers are build-time deps of the wheels that are not installed
# by `pip install pin`, but their headers are needed to compile against it.
PIN_VERSION="4.1.0"
PY_PKGS=(
  "pin==${PIN_VERSION}"
  "cmeel-eigen==3.4.1"
  "cmeel-urdfdom-headers==3.0.0"
  "example-robot-data==6.0.0"
)

CXX="${CXX:-g++}"
CXXFLAGS_BENCH=(-std=c++17 -O3 -DNDEBUG)

WANT_PREBUILT=0
for arg in "$@"; do
  case "$arg" in
    --prebuilt) WANT_PREBUILT=1 ;;
    *) echo "usage: $0 [--prebuilt]" >&2; exit 2 ;;
  esac
done

mkdir -p "$BUILD"

if ! command -v "$CXX" >/dev/null 2>&1; then
  echo "[pinocchio-bench] $CXX not found, installing g++ via apt" >&2
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq g++ >/dev/null
fi

PYTHON="${PYTHON:-python3}"
STAMP="$VENV/.pkgs"
WANT_STAMP="$(printf '%s\n' "${PY_PKGS[@]}")"
if [[ ! -x "$VENV/bin/python" ]] || [[ "$(cat "$STAMP" 2>/dev/null || true)" != "$WANT_STAMP" ]]; then
  echo "[pinocchio-bench] creating venv with ${PY_PKGS[*]}" >&2
  if [[ ! -x "$VENV/bin/python" ]]; then
    "$PYTHON" -m venv "$VENV"
  fi
  "$VENV/bin/pip" install -q --disable-pip-version-check "${PY_PKGS[@]}"
  printf '%s' "$WANT_STAMP" > "$STAMP"
fi

PREFIX="$("$VENV/bin/python" -c 'import sysconfig, os; print(os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix"))')"
if [[ ! -f "$PREFIX/include/pinocchio/config.hpp" ]]; then
  echo "[pinocchio-bench] Pinocchio headers not found under $PREFIX" >&2
  exit 1
fi
echo "$PREFIX" > "$BUILD/prefix.txt"

INC=(
  -I"$PREFIX/include"
  -I"$PREFIX/include/eigen3"
  -I"$PREFIX/include/urdfdom_headers"
  -I"$PREFIX/include/urdfdom"
)
# Same definitions that Pinocchio's exported CMake targets
# (pinocchio::pinocchio_headers / pinocchio_parsers) put on consumers, except
# PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION (see below).
DEFS=(
  -DBOOST_MPL_LIMIT_LIST_SIZE=30
  -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -DPINOCCHIO_WITH_URDFDOM
  -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3
  -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0
  -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0
)
LIBS=(
  -L"$PREFIX/lib" -Wl,-rpath,"$PREFIX/lib"
  -lpinocchio_parsers -lpinocchio_default
  -lurdfdom_model -lboost_filesystem -lboost_serialization
)

CXX_VERSION="$("$CXX" --version | head -n1)"

build_one() { # $1 = output, rest = extra flags
  local out="$1"; shift
  local compiler_string="$CXX_VERSION: $CXX ${CXXFLAGS_BENCH[*]}${*:+ $*}"
  local sig="$compiler_string|${PY_PKGS[*]}|$(sha256sum "$HERE/bench.cpp" | cut -d' ' -f1)"
  if [[ -x "$out" && "$(cat "$out.sig" 2>/dev/null || true)" == "$sig" ]]; then
    echo "[pinocchio-bench] $out is up to date" >&2
    return 0
  fi
  echo "[pinocchio-bench] compiling $out (takes ~2-3 min on 2 cores)" >&2
  "$CXX" "${CXXFLAGS_BENCH[@]}" "$@" "${INC[@]}" "${DEFS[@]}" \
    -DBENCH_COMPILER_STRING="\"$compiler_string\"" \
    "$HERE/bench.cpp" -o "$out.tmp" "${LIBS[@]}"
  mv "$out.tmp" "$out"
  printf '%s' "$sig" > "$out.sig"
}

# Main binary: algorithm templates instantiated in bench.cpp with -O3.
build_one "$BUILD/bench"
# Optional: call the precompiled instantiations shipped in libpinocchio_default.so.
if [[ "$WANT_PREBUILT" == 1 ]]; then
  build_one "$BUILD/bench_prebuilt" -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
fi

# Robot models from example-robot-data, for convenience.
echo "$PREFIX/share/example-robot-data/robots" > "$BUILD/robots_dir.txt"
echo "[pinocchio-bench] done: $BUILD/bench" >&2
