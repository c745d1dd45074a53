#!/usr/bin/env bash
# Fuzz the core's parsers with atheris + libFuzzer, under ASan and UBSan.
#
#   bash tests/fuzz/run.sh --runs 1000000            # 1M executions per parser
#   bash tests/fuzz/run.sh --seconds 20 obj attach   # 20 s for each parser named
#   bash tests/fuzz/run.sh --runs 200000 --differential skel   # also compare with pyskin.reference
#   bash tests/fuzz/run.sh --runs 200000 bvh                   # the BVH reader and writer
#   bash tests/fuzz/run.sh --rebuild --build-only              # only (re)build, fuzz nothing
#
# Parsers default to: skel obj attach gltf bvh (one after the other; gltf is the .gltf/.glb
# reader, tests/fuzz/fuzz_gltf.py, bvh the BVH reader and writer, tests/fuzz/fuzz_bvh.py, the
# others tests/fuzz/fuzz_parsers.py). The first run builds, in
# $PYSKIN_FUZZ_DIR (default: .fuzz in the repository; ignored by git):
#   venv/               a venv with atheris, numpy and pyskin built by clang with
#                       -fsanitize=fuzzer-no-link (coverage) and PYSKIN_SANITIZE=ON (ASan+UBSan)
#   asan_with_fuzzer.so the ASan runtime merged with libFuzzer, preloaded into python
#   corpus/<parser>/    the corpus libFuzzer grows (seeds come from tests/fuzz/corpus/<parser>)
#   artifacts/          inputs that crashed, and a log per parser
# Pass --rebuild after a change to the C++ parsers. Exits non-zero on any finding.
# Needs clang (apt-get install clang) and network access to PyPI for the first build.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
DIR="${PYSKIN_FUZZ_DIR:-$ROOT/.fuzz}"
mode=() parsers=() extra=() rebuild=0 build_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) mode=(-runs="$2"); shift 2 ;;
    --seconds) mode=(-max_total_time="$2"); shift 2 ;;
    --differential) extra+=(--differential); shift ;;
    --rebuild) rebuild=1; shift ;;
    --build-only) build_only=1; shift ;;
    skel|obj|attach|gltf|bvh) parsers+=("$1"); shift ;;
    -*) extra+=("$1"); shift ;;  # passed on to libFuzzer, e.g. -jobs=1 -max_len=4096
    *) echo "run.sh: unknown argument $1 (parsers are skel, obj, attach, gltf, bvh)" >&2; exit 2 ;;
  esac
done
[ ${#mode[@]} -gt 0 ] || [ "$build_only" = 1 ] || { echo "usage: run.sh (--runs N | --seconds S) [--differential] [--rebuild] [skel] [obj] [attach] [gltf] [bvh]" >&2; exit 2; }
[ ${#parsers[@]} -gt 0 ] || parsers=(skel obj attach gltf bvh)
command -v clang++ >/dev/null || { echo "run.sh: needs clang (apt-get install clang)" >&2; exit 1; }

rt="$(clang++ -print-resource-dir)/lib/linux"
mkdir -p "$DIR/artifacts"
if [ ! -f "$DIR/asan_with_fuzzer.so" ]; then
  # As atheris documents for sanitized native extensions: libFuzzer must live in the same
  # preloaded library as the ASan runtime, or ASan's weak coverage hooks win.
  tmp="$(mktemp -d)"
  cp "$rt/libclang_rt.asan-x86_64.a" "$tmp/asan.a"
  ar d "$tmp/asan.a" asan_preinit.cpp.o
  clang++ -shared -o "$DIR/asan_with_fuzzer.so" -Wl,--whole-archive "$rt/libclang_rt.fuzzer_no_main-x86_64.a" \
    "$tmp/asan.a" "$rt/libclang_rt.asan_cxx-x86_64.a" -Wl,--no-whole-archive -lpthread -ldl -lrt
  rm -rf "$tmp"
fi
if [ ! -x "$DIR/venv/bin/python" ]; then
  python3 -m venv "$DIR/venv"
  "$DIR/venv/bin/pip" install -q numpy pillow atheris "scikit-build-core>=1.0" "pybind11>=2.12" ninja cmake
  rebuild=1
fi
if [ "$rebuild" = 1 ] || ! "$DIR/venv/bin/python" -c "import pyskin._core" 2>/dev/null; then
  (cd "$ROOT" && CC=clang CXX=clang++ nice -n 10 "$DIR/venv/bin/pip" install -q --no-build-isolation . \
    -C build-dir="$DIR/build" -C cmake.build-type=RelWithDebInfo \
    -C cmake.define.PYSKIN_SANITIZE=ON -C cmake.define.CMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link)
fi
[ "$build_only" = 1 ] && exit 0

export LD_PRELOAD="$DIR/asan_with_fuzzer.so"
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=0:allocator_may_return_null=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
status=0
for p in "${parsers[@]}"; do
  mkdir -p "$DIR/corpus/$p"
  log="$DIR/artifacts/$p.log"
  echo "== fuzzing the $p parser (${mode[*]}), log in $log"
  # The text parsers share one harness; the glTF and BVH readers (pure Python over numpy) have their own.
  case "$p" in
    gltf) harness=(tests/fuzz/fuzz_gltf.py) ;;
    bvh) harness=(tests/fuzz/fuzz_bvh.py) ;;
    *) harness=(tests/fuzz/fuzz_parsers.py --parser "$p") ;;
  esac
  if (cd "$ROOT" && nice -n 10 "$DIR/venv/bin/python" "${harness[@]}" "${extra[@]}" \
        -artifact_prefix="$DIR/artifacts/$p-" -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
        "${mode[@]}" "$DIR/corpus/$p" "$ROOT/tests/fuzz/corpus/$p") >"$log" 2>&1; then
    grep -E "stat::number_of_executed_units|Done [0-9]+ runs" "$log" | tail -2
  else
    status=1
    echo "!! $p: finding (see $log and $DIR/artifacts/$p-*)"
    tail -40 "$log"
  fi
  if grep -qE "ERROR: AddressSanitizer|runtime error:|ERROR: libFuzzer" "$log"; then
    status=1
    echo "!! $p: sanitizer report in $log"
  fi
done
exit $status
