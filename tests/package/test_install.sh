#!/usr/bin/env bash
# cmake --install into a temporary prefix, then use it as a user would: build consumer.c once with
# pkg-config and once with find_package(haze) (a separate CMake project), run both, run the
# installed haze --version, read the man page with man -l, and check the installed files.
# usage: test_install.sh BUILD_DIR CMAKE C_COMPILER VERSION VDB_FILE [SANITIZE]
set -euo pipefail
build=$1 cmake=$2 cc=$3 version=$4 vdb=$5 sanitize=${6:-}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d /tmp/haze_install_test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
fail() { echo "test_install: $*" >&2; exit 1; }

"$cmake" --install "$build" --prefix "$prefix" >"$tmp/install.log" || {
  cat "$tmp/install.log" >&2; fail "cmake --install failed"; }
libdir=$(dirname "$(find "$prefix" -name haze.pc -path '*/pkgconfig/*' | head -1)")
libdir=${libdir%/pkgconfig}
[ -d "$libdir" ] || fail "no haze.pc installed"

# The installed files.
major_minor=${version%.*}
for f in bin/haze include/haze/haze.h include/haze/version.h include/haze/tree.h \
         include/haze_bridge.h share/man/man1/haze.1; do
  [ -f "$prefix/$f" ] || fail "missing $f"
done
for f in libhaze.a libhaze.so "libhaze.so.$major_minor" "libhaze.so.$version" pkgconfig/haze.pc \
         cmake/haze/hazeConfig.cmake cmake/haze/hazeConfigVersion.cmake \
         cmake/haze/hazeTargets.cmake; do
  [ -e "$libdir/$f" ] || fail "missing ${libdir#$prefix/}/$f"
done
soname=$(objdump -p "$libdir/libhaze.so.$version" | awk '$1 == "SONAME" {print $2}')
[ "$soname" = "libhaze.so.$major_minor" ] || fail "SONAME is '$soname', want libhaze.so.$major_minor"
# The static archive holds the core and the bridge.
nm -g --defined-only "$libdir/libhaze.a" 2>/dev/null | grep -w haze_render >/dev/null || fail "libhaze.a lacks haze_render"
nm -g --defined-only "$libdir/libhaze.a" 2>/dev/null | grep -w haze_vdb_load >/dev/null || fail "libhaze.a lacks haze_vdb_load"
grep -q "#define HAZE_VERSION_STRING \"$version\"" "$prefix/include/haze/version.h" ||
  fail "version.h does not say $version"

# The command and its man page.
out=$("$prefix/bin/haze" --version) || fail "haze --version failed"
[ "$out" = "haze $version" ] || fail "haze --version printed '$out'"
man_text=$(MANWIDTH=80 man -l "$prefix/share/man/man1/haze.1" 2>"$tmp/man.err") ||
  fail "man -l haze.1 failed: $(cat "$tmp/man.err")"
for want in "SYNOPSIS" "haze render" "--estimator" "haze info" "haze compare" "EXIT STATUS" \
            "haze $version"; do
  grep -qF -- "$want" <<<"$man_text" || fail "the man page lacks '$want'"
done

extra=()
post=()
if [ -n "$sanitize" ]; then # an instrumented library: the C++ runtimes too (the bridge is C++)
  extra=(-fsanitize="$sanitize" -fsanitize-link-c++-runtime)
  post=(-lstdc++)
fi
export LD_LIBRARY_PATH="$libdir${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"

# pkg-config.
export PKG_CONFIG_PATH="$libdir/pkgconfig"
[ "$(pkg-config --modversion haze)" = "$version" ] || fail "pkg-config --modversion haze"
# shellcheck disable=SC2046
"$cc" "${extra[@]}" -std=c11 -Wall -Werror -o "$tmp/consumer_pc" "$here/consumer.c" \
  $(pkg-config --cflags --libs haze) -lm "${post[@]}" || fail "cannot build against pkg-config's flags"
"$tmp/consumer_pc" "$vdb" || fail "the pkg-config build failed"
ldd "$tmp/consumer_pc" | grep >/dev/null "libhaze.so.$major_minor => $libdir/" ||
  fail "the pkg-config build does not load the installed libhaze.so"

# The static archive with pkg-config --static (OpenVDB, TBB, OpenEXR and the rest come from its
# private requirements), replacing -lhaze by the archive so the linker cannot pick the .so.
static_libs=$(pkg-config --static --libs haze) || fail "pkg-config --static --libs haze"
static_libs=${static_libs/-lhaze /$libdir/libhaze.a }
# shellcheck disable=SC2086
"$cc" "${extra[@]}" -std=c11 -Wall -Werror -o "$tmp/consumer_static" "$here/consumer.c" \
  $(pkg-config --cflags haze) $static_libs "${post[@]}" || fail "cannot build against libhaze.a"
"$tmp/consumer_static" "$vdb" || fail "the static build failed"
if ldd "$tmp/consumer_static" | grep >/dev/null libhaze; then fail "the static build loads libhaze.so"; fi

# find_package(haze) from another CMake project.
flags=${sanitize:+-fsanitize=$sanitize}
"$cmake" -S "$here" -B "$tmp/cmake" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_C_COMPILER="$cc" \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" -DHAZE_WANT_VERSION="$version" \
  -DHAZE_CONSUMER_LINK_OPTIONS="${sanitize:+-fsanitize-link-c++-runtime}" \
  -DHAZE_CONSUMER_LIBS="${sanitize:+stdc++}" \
  >"$tmp/cmake.log" 2>&1 || { cat "$tmp/cmake.log" >&2; fail "find_package(haze) failed"; }
"$cmake" --build "$tmp/cmake" >"$tmp/build.log" 2>&1 || {
  cat "$tmp/build.log" >&2; fail "cannot build with haze::haze"; }
"$tmp/cmake/consumer" "$vdb" || fail "the find_package build failed"
echo "test_install: OK ($prefix)"
