#!/usr/bin/env bash
# The main job: builds the library and the C FDM demo, then flies a glider
# along Pine Mountain on the bundled DEM in 12 m/s of wind from 315°,
# printing the flight log and a summary. Extra arguments go to fdm_demo
# (for example --wind 0, --seconds 300, --preset balanced). Installs cmake
# with pip into .venv-tools when the machine has none.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/tools.sh
cmake -S examples_c -B target/c -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build target/c -j 2 --target fdm_demo
exec target/c/fdm_demo "$@"
