#!/bin/sh
# Installs the build into a fresh prefix, then builds and runs a consumer
# against it twice: with pkg-config, and with CMake's find_package(windsph).
#   install_test.sh CMAKE C_COMPILER BUILD_DIR SOURCE_DIR
set -eu
cmake="$1"; cc="$2"; build="$3"; src="$4"
work="$build/install-test"
prefix="$work/prefix"
rm -rf "$work"
mkdir -p "$work"
"$cmake" --install "$build" --prefix "$prefix"
for f in include/windsph.h lib/libwindsph.so lib/libwindsph.so.0 lib/pkgconfig/windsph.pc \
         lib/cmake/windsph/windsph-config.cmake lib/cmake/windsph/windsph-config-version.cmake; do
  [ -e "$prefix/$f" ] || { echo "not installed: $f"; exit 1; }
done
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
echo "pkg-config: $(pkg-config --modversion windsph): $(pkg-config --cflags --libs windsph)"
# shellcheck disable=SC2046
"$cc" -std=c99 -Wall -Wextra -Werror -pedantic "$src/consumer/consumer.c" \
  $(pkg-config --cflags --libs windsph) -o "$work/consumer_pkgconfig"
LD_LIBRARY_PATH="$prefix/lib" "$work/consumer_pkgconfig"
"$cmake" -S "$src/consumer" -B "$work/cmake" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_C_COMPILER="$cc" >/dev/null
"$cmake" --build "$work/cmake" >/dev/null
"$work/cmake/consumer"
echo "install test: pkg-config and find_package consumers built and ran"
