#!/usr/bin/env bash
# Every test: the Rust suite (cargo test), then the C side with CMake and
# ctest (the C ABI under ASan/UBSan and valgrind when present, 100 000
# random calls under ASan/UBSan, determinism through the C API, sampling
# from several threads under ASan/UBSan and ThreadSanitizer when present,
# the C++ header unit, exports and SONAME, the FDM demo's climb and sink
# and its run under valgrind, the install with pkg-config and
# find_package). Installs cmake and pkg-config with pip into .venv-tools
# when the machine has none.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --no-fail-fast
. scripts/tools.sh
cmake -S examples_c -B target/c -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build target/c -j 2
cd target/c && ctest --output-on-failure
