#!/usr/bin/env bash
# Every test: the Rust suite (cargo test), then the C and C++ tests of the C
# ABI (CMake + ctest: ASan/UBSan, valgrind when present, exports and SONAME).
# Installs cmake with pip into .venv-tools when the machine has none.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --no-fail-fast
if ! command -v cmake >/dev/null 2>&1; then
  if [ ! -x .venv-tools/bin/cmake ]; then
    echo "cmake not found: installing it with pip into .venv-tools"
    python3 -m venv .venv-tools
    .venv-tools/bin/pip install --quiet "cmake>=3.16"
  fi
  export PATH="$PWD/.venv-tools/bin:$PATH"
fi
cmake -S examples_c -B target/c -DCMAKE_BUILD_TYPE=Debug
cmake --build target/c -j 2
cd target/c && ctest --output-on-failure
