#!/usr/bin/env bash
# gaitid bootstrap: install the Debian packages, build, then run either the
# demo (`demo`, README command 1) or the whole test suite (`test`, README
# command 2, called by .ci/run).
#
#   bash deploy/bootstrap.sh demo     # install, build, run the end-to-end demo
#   bash deploy/bootstrap.sh test     # install, build, run every test suite
#
# Environment: GAIT_DATA (real data, default ../shared/data when present),
# GAIT_BUILD (build folder, default build), GAIT_SKIP_APT=1 to skip apt,
# GAIT_NO_SANITIZE=1 to skip the ASan+UBSan pass of `test`.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
mode=${1:-demo}
build=${GAIT_BUILD:-build}

if [ -z "${GAIT_DATA:-}" ] && [ -d "$here/../shared/data" ]; then
  export GAIT_DATA="$here/../shared/data"
fi
# Every DDS process we start uses the loopback-only configuration.
export CYCLONEDDS_URI="file://$here/deploy/cyclonedds/loopback.xml"

install_packages() {
  [ "${GAIT_SKIP_APT:-0}" = 1 ] && return 0
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  # shellcheck disable=SC2046
  local want missing=()
  while read -r want || [ -n "$want" ]; do
    [ -z "$want" ] && continue
    dpkg-query -W -f='${Status}' "$want" 2>/dev/null | grep -q "install ok installed" || missing+=("$want")
  done < deploy/debian-packages.txt
  if [ ${#missing[@]} -gt 0 ]; then
    echo "bootstrap: installing ${missing[*]}"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}"
  fi
}

configure() { # dir extra-args...
  local dir=$1; shift
  if [ -f "$dir/build.ninja" ]; then
    meson setup --reconfigure "$dir" "$@" >/dev/null
  else
    meson setup "$dir" "$@" >/dev/null
  fi
}

install_packages
case "$mode" in
  demo)
    configure "$build"
    ninja -C "$build"
    exec "$build/clients/gait" demo
    ;;
  test)
    werror=-Dwerror=true
    configure "$build" $werror
    ninja -C "$build"
    status=0
    meson test -C "$build" --print-errorlogs --num-processes 2 || status=1
    if [ "${GAIT_NO_SANITIZE:-0}" != 1 ]; then
      # Address + undefined behaviour (+ leak) sanitizers over the unit,
      # data and fuzz suites and the daemon's integration tests (gaitd and
      # gait run instrumented too); the demo and the benchmarks run in the
      # plain build only. GCC's -Warray-bounds/-Wstringop warnings are
      # unreliable with the sanitizers' instrumentation, so werror stays
      # with the plain build.
      configure "$build-asan" -Db_sanitize=address,undefined -Db_lundef=false -Dbenchmarks=false
      ninja -C "$build-asan"
      meson test -C "$build-asan" --print-errorlogs --num-processes 2 --suite unit --suite data \
        --suite fuzz --suite sanitize || status=1
      # Thread sanitizer over the same integration tests: gaitd's workers,
      # pool, refiner, trainer and store under real load. Cyclone DDS is not
      # instrumented; tests/tsan.supp says why its reports are suppressed.
      # GCC's target_clones are off under TSan (see core/src/kin).
      configure "$build-tsan" -Db_sanitize=thread -Dbenchmarks=false
      # only what suite sanitize runs is built (meson's own list of it;
      # python3 is meson's interpreter)
      its=$(meson introspect "$build-tsan" --tests | python3 -c '
import json, os, sys
b = os.path.realpath(sys.argv[1])
for t in json.load(sys.stdin):
    if any(s.endswith(":sanitize") for s in t["suite"]):
        print(os.path.relpath(os.path.realpath(t["cmd"][0]), b))' "$build-tsan")
      # shellcheck disable=SC2086
      ninja -C "$build-tsan" daemon/gaitd clients/gait $its
      TSAN_OPTIONS="suppressions=$PWD/tests/tsan.supp second_deadlock_stack=1 halt_on_error=1" \
        meson test -C "$build-tsan" --no-rebuild --print-errorlogs --num-processes 1 \
        --suite sanitize || status=1
    fi
    # A second compiler, when the machine has one (clang is not installed
    # for this): the library, daemon and clients build with -Werror too.
    if command -v clang >/dev/null 2>&1 && command -v clang++ >/dev/null 2>&1; then
      if CC=clang CXX=clang++ configure "$build-clang" -Dwerror=true -Dtests=disabled -Dbenchmarks=false &&
        ninja -C "$build-clang" >"$build-clang/ninja.log" 2>&1; then
        echo "clang build: ok"
      else
        tail -40 "$build-clang/ninja.log" >&2 2>/dev/null
        echo "clang build failed" >&2
        status=1
      fi
    fi
    exit $status
    ;;
  bench)
    configure "$build" -Dbuildtype=release -Db_ndebug=true
    ninja -C "$build"
    meson test -C "$build" --benchmark --verbose
    ;;
  *)
    echo "usage: bash deploy/bootstrap.sh demo|test|bench" >&2
    exit 2
    ;;
esac
