#!/usr/bin/env bash
# Fuzzes the core with libFuzzer (test/fuzz/README.md).
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET]   default 30: about 90 s for the three targets
#   scripts/fuzz.sh 600                    the longer run
#
# Builds build-fuzz/ (clang, ASan + UBSan + libFuzzer), runs every target on a
# temporary copy of its seed corpus and stored crash inputs
# (test/fuzz/corpus/<target>/, test/fuzz/regress/<target>/: never written), prints one line per target and exits non-zero if any target
# crashed; the crashing input is kept under build-fuzz/crashes/<target>/.
# Environment: FUZZ_TARGETS="fuzz_wkb fuzz_pipeline fuzz_locator" (which to run),
# FUZZ_JOBS=2 (build parallelism), FUZZ_FLAGS (more libFuzzer flags; the
# last of a flag wins, e.g. FUZZ_FLAGS=-timeout=30).
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top" || exit 1
secs=${1:-30}
case "$secs" in '' | *[!0-9]*) echo "usage: scripts/fuzz.sh [SECONDS_PER_TARGET]" >&2; exit 2 ;; esac
targets=${FUZZ_TARGETS:-fuzz_wkb fuzz_pipeline fuzz_locator}
build="build-fuzz"

gen=()
[ -f "$build/CMakeCache.txt" ] || { command -v ninja >/dev/null && gen=(-G Ninja); }
mkdir -p "$build"
if ! cmake -S test/fuzz -B "$build" -DCMAKE_CXX_COMPILER=clang++ "${gen[@]}" >"$build/configure.log" 2>&1; then
  cat "$build/configure.log"; echo "fuzz: configuring $build failed" >&2; exit 1
fi
# the compiler's progress as it goes ("fuzz: [3/21] Building ..."), the
# whole output in build.log
echo "fuzz: building $build (clang, ASan + UBSan + libFuzzer)"
# shellcheck disable=SC2086
cmake --build "$build" -j "${FUZZ_JOBS:-2}" --target $targets 2>&1 | tee "$build/build.log" |
  grep --line-buffered -E '^\[ *[0-9]+(/[0-9]+|%)\] (Building|Linking)' | sed -u 's/^/fuzz: /'
if [ "${PIPESTATUS[0]}" -ne 0 ]; then
  tail -n 60 "$build/build.log"; echo "fuzz: building $build failed" >&2; exit 1
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/ppc-fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT
status=0
for t in $targets; do
  corpus="$work/$t"
  crashes="$build/crashes/$t"
  log="$build/$t.log"
  mkdir -p "$corpus" "$crashes"
  # the seeds and the stored crash inputs (test/fuzz/regress) start the run
  cp test/fuzz/corpus/"$t"/* test/fuzz/regress/"$t"/* "$corpus"/ 2>/dev/null || true
  stamp="$work/$t.start"
  touch "$stamp"
  before=$(find "$crashes" -type f | wc -l)
  start=$(date +%s)
  # The first finding (crash, sanitizer report, leak, timeout, out of memory)
  # stops the target; libFuzzer writes its input to $crashes.
  read -r -a extra <<<"${FUZZ_FLAGS:-}"
  UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1} \
    "$build/$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$crashes/" "${extra[@]}" "$corpus" >"$log" 2>&1
  rc=$?
  end=$(date +%s)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  [ -n "$execs" ] || execs=$(grep -o '^#[0-9]*' "$log" | tail -n 1 | tr -d '#')
  found=$(($(find "$crashes" -type f | wc -l) - before))
  [ "$rc" -ne 0 ] && [ "$found" -eq 0 ] && found=1   # a failure that wrote no input
  echo "fuzz $t: ${execs:-0} executions in $((end - start)) s, $found crashes"
  if [ "$rc" -ne 0 ] || [ "$found" -ne 0 ]; then
    status=1
    grep -E 'ERROR: |runtime error|property violated|Test unit written to|SUMMARY' "$log" | head -n 8 | sed 's/^/  /'
    find "$crashes" -type f -newer "$stamp" | while read -r f; do
      echo "  crash file: $f   (reproduce: $build/$t $f)"
    done
    echo "  log: $log"
  fi
done
exit $status
