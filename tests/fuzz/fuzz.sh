#!/usr/bin/env bash
# Builds and runs the libFuzzer targets of tests/fuzz in their own clang build dir.
#   fuzz.sh build SOURCE_DIR FUZZ_BUILD_DIR          configure (once) and build every target
#   fuzz.sh run SOURCE_DIR FUZZ_BUILD_DIR TARGET N   run TARGET on N inputs (seeds first)
# Exit 77 (ctest: skipped) when clang with libFuzzer is not installed, or (run) when the
# build did not produce the target. A crash, leak or sanitizer report fails the run and
# leaves the input in FUZZ_BUILD_DIR/artifacts/. A longer run: docs/security.md.
set -euo pipefail
mode=$1 src=$2 dir=$3

have_libfuzzer() {
  command -v clang++ >/dev/null 2>&1 || return 1
  echo 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }' |
    clang++ -x c++ -fsanitize=fuzzer - -o "${TMPDIR:-/tmp}/softarm_fuzz_probe.$$" >/dev/null 2>&1 || return 1
  rm -f "${TMPDIR:-/tmp}/softarm_fuzz_probe.$$"
}

if ! have_libfuzzer; then
  echo "SKIPPED: clang++ with libFuzzer (-fsanitize=fuzzer) is not installed (Debian: clang, libclang-rt-14-dev)"
  exit 77
fi

case "$mode" in
  build)
    if [[ ! -f "$dir/CMakeCache.txt" ]]; then
      generator=()
      command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)
      CC=clang CXX=clang++ cmake -S "$src" -B "$dir" "${generator[@]}" \
        -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSOFTARM_FUZZ=ON -DSOFTARM_BUILD_TESTS=OFF \
        -DSOFTARM_BUILD_BENCHMARKS=OFF -DSOFTARM_NATIVE=OFF >/dev/null
    fi
    nice cmake --build "$dir" --target fuzz_all -j "${SOFTARM_FUZZ_JOBS:-2}"
    ;;
  run)
    target=$4 runs=$5
    bin="$dir/tests/fuzz/$target"
    if [[ ! -x "$bin" ]]; then
      echo "SKIPPED: $bin was not built (fuzz.build failed or was skipped)"
      exit 77
    fi
    corpus="$dir/corpus/$target"
    mkdir -p "$corpus" "$dir/artifacts"
    # Seeds into the corpus, then N inputs; detect_leaks off: protobuf's and spdlog's
    # process-lifetime singletons are not leaks of ours.
    ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
      "$bin" --seeds="$corpus" -runs="$runs" -max_len=65536 -rss_limit_mb=2048 -timeout=20 \
      -artifact_prefix="$dir/artifacts/$target-" -print_final_stats=1 "$corpus"
    ;;
  *)
    echo "usage: fuzz.sh build|run ..." >&2
    exit 2
    ;;
esac
