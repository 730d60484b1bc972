#!/bin/sh
# The shared library has SONAME libwindsph.so.<major>, exports only wsph_*
# symbols, and needs nothing beyond the C runtime.
set -eu
lib="$1"
soname=$(readelf -d "$lib" | sed -n 's/.*Library soname: \[\(.*\)\].*/\1/p')
[ "$soname" = "libwindsph.so.0" ] || { echo "SONAME is '$soname'"; exit 1; }
bad=$(nm -D --defined-only "$lib" | awk '{print $3}' | grep -v '^wsph_' || true)
[ -z "$bad" ] || { echo "exports beyond wsph_*:"; echo "$bad"; exit 1; }
needed=$(readelf -d "$lib" | sed -n 's/.*Shared library: \[\(.*\)\].*/\1/p')
for n in $needed; do
  case "$n" in
    libc.so.*|libm.so.*|libgcc_s.so.*|ld-linux*|libpthread.so.*|libdl.so.*|librt.so.*) ;;
    *) echo "needs $n beyond the C runtime"; exit 1 ;;
  esac
done
echo "SONAME $soname; $(nm -D --defined-only "$lib" | wc -l) symbols, all wsph_*; needs: $needed"
