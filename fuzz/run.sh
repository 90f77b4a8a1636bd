#!/usr/bin/env bash
# fuzz/run.sh SECONDS [HARNESS...]: builds the libFuzzer harnesses and runs them.
#
#   bash fuzz/run.sh 600                    # every harness 10 minutes (2 at a time)
#   bash fuzz/run.sh 60 fuzz_units          # one harness, 1 minute
#   bash fuzz/run.sh 0                      # CI: each harness once over its seed corpus
#
# Needs clang and its runtime (Debian: clang, libclang-rt-14-dev) and the project's
# dependencies (pkg-config: gsl inih libcjson udunits). Everything is compiled here with clang,
# -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1: the library
# sources (src/*.c; one that does not compile is skipped, which fails only the harnesses that
# need it), app/options.c and the harnesses fuzz/fuzz_*.c, into $MFT_FUZZ_BUILD (default
# /tmp/mft-fuzz-build). Each harness runs on a fresh copy of fuzz/corpus/<harness>/ (the seeds
# are never modified; the grown corpus is left in $MFT_FUZZ_BUILD/work/<harness>/, crash inputs
# in $MFT_FUZZ_BUILD/artifacts/<harness>/, the log in $MFT_FUZZ_BUILD/logs/<harness>.log) with
#   -max_total_time=SECONDS -timeout=10 -rss_limit_mb=2048 -detect_leaks=1
# (SECONDS = 0: -runs=0, i.e. the corpus is executed once, no mutation), at most
# MFT_FUZZ_JOBS (default 2) harnesses at a time. Exit status 0 only when every harness built
# and ended without a crash, leak, timeout, out-of-memory or sanitizer report; a table of
# executions and coverage (libFuzzer's final cov: and ft:, seed count and final corpus:
# inputs/bytes) is printed at the end.
# MFT_FUZZ_UDUNITS_CACHE: 1 keeps one UDUNITS-2 database for the process (fuzz/udunits_cache.c;
# default for SECONDS > 0, for speed), 0 loads it at every parse as the library does (default
# for SECONDS = 0). fuzz/lsan.supp, when present, is given to LeakSanitizer; fuzz/<harness>.dict,
# when present, is the harness's libFuzzer dictionary.
set -euo pipefail

usage() { echo "usage: $0 SECONDS [HARNESS...]" >&2; exit 2; }
[ $# -ge 1 ] || usage
seconds=$1; shift
[[ $seconds =~ ^[0-9]+$ ]] || usage

fuzz_dir=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$fuzz_dir/.." && pwd)
build=${MFT_FUZZ_BUILD:-/tmp/mft-fuzz-build}
jobs=${MFT_FUZZ_JOBS:-2}
cc=${CC_FUZZ:-clang}
all_harnesses=(fuzz_scenario fuzz_units fuzz_surface_csv fuzz_options fuzz_fit_csv)
if [ $# -gt 0 ]; then harnesses=("$@"); else harnesses=("${all_harnesses[@]}"); fi
for h in "${harnesses[@]}"; do
  [ -f "$fuzz_dir/$h.c" ] || { echo "run.sh: no harness $fuzz_dir/$h.c" >&2; exit 2; }
done
if [ "$seconds" -gt 0 ]; then
  export MFT_FUZZ_UDUNITS_CACHE=${MFT_FUZZ_UDUNITS_CACHE:-1}
else
  export MFT_FUZZ_UDUNITS_CACHE=${MFT_FUZZ_UDUNITS_CACHE:-0}
fi

command -v "$cc" >/dev/null || { echo "run.sh: $cc not found (Debian: clang libclang-rt-14-dev)" >&2; exit 2; }
pkgs="gsl inih libcjson udunits"
pkg_cflags=$(pkg-config --cflags $pkgs)
pkg_libs=$(pkg-config --libs $pkgs)
sanitize="-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined"
cflags="$sanitize -g -O1 -fno-omit-frame-pointer -std=c11 -D_POSIX_C_SOURCE=200809L
        -DMFT_VERSION_STRING=\"fuzz\" -I$root/include -I$root/src -I$root/app $pkg_cflags"
warn="-Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes"

# ---- build ----------------------------------------------------------------------------------
mkdir -p "$build/obj" "$build/bin" "$build/logs"
echo "== building in $build"
export cc cflags build
compile() { # source object
  $cc $cflags -w -c "$1" -o "$2" 2>"$2.err" || { echo "   skipped $1 (does not compile: $2.err)"; rm -f "$2"; }
}
export -f compile
rm -f "$build"/obj/*.o
for src in "$root"/src/*.c "$root"/app/options.c; do
  echo "$src $build/obj/$(basename "$src" .c).o"
done | xargs -P "$jobs" -n 2 bash -c 'compile "$0" "$1"'
rm -f "$build/libmft_fuzz.a"
ar rcs "$build/libmft_fuzz.a" "$build"/obj/*.o

declare -A built
build_fail=0
for h in "${harnesses[@]}"; do
  extra=""
  case $h in fuzz_scenario|fuzz_units) extra="$fuzz_dir/udunits_cache.c -ldl" ;; esac
  # an archive: only the objects a harness needs are linked (app/options.o wants cli_error,
  # which only fuzz_options defines)
  if $cc $cflags $warn -Werror "$fuzz_dir/$h.c" $extra "$build/libmft_fuzz.a" $pkg_libs -lm \
       -o "$build/bin/$h" 2>"$build/logs/$h.build.log"; then
    built[$h]=1
  else
    echo "   $h: build failed (see $build/logs/$h.build.log):"; sed -n 1,15p "$build/logs/$h.build.log"
    build_fail=1
  fi
done

# ---- run ------------------------------------------------------------------------------------
supp="$fuzz_dir/lsan.supp"
lsan_opts="detect_leaks=1"
[ -f "$supp" ] && lsan_opts="$lsan_opts:suppressions=$supp:print_suppressions=0"
export LSAN_OPTIONS="$lsan_opts"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:allocator_may_return_null=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

run_one() { # harness
  local h=$1 work="$build/work/$1" art="$build/artifacts/$1/" log="$build/logs/$1.log"
  rm -rf "$work" "$art" "$build/tmp/$h"; mkdir -p "$work" "$art" "$build/tmp/$h"
  if [ -d "$fuzz_dir/corpus/$h" ]; then cp -r "$fuzz_dir/corpus/$h/." "$work/"; fi
  local mode=(-max_total_time="$seconds")
  [ "$seconds" -eq 0 ] && mode=(-runs=0)
  local dict=()
  [ -f "$fuzz_dir/$h.dict" ] && dict=(-dict="$fuzz_dir/$h.dict")
  # LeakSanitizer prints an empty line for every check that found only suppressed leaks
  # (lsan.supp): dropped from the log
  set +e
  MFT_FUZZ_TMPDIR="$build/tmp/$h" "$build/bin/$h" "${mode[@]}" "${dict[@]}" -timeout=10 \
      -rss_limit_mb=2048 -detect_leaks=1 -print_final_stats=1 -artifact_prefix="$art" "$work" 2>&1 | sed '/^$/d' >"$log"
  local rc=${PIPESTATUS[0]}
  set -e
  rm -rf "$build/tmp/$h"
  echo "$rc" >"$log.rc"
}

echo "== running ${harnesses[*]} for ${seconds}s each, $jobs at a time (udunits cache: $MFT_FUZZ_UDUNITS_CACHE)"
running=0
for h in "${harnesses[@]}"; do
  [ -n "${built[$h]:-}" ] || continue
  rm -f "$build/logs/$h.log.rc"
  run_one "$h" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then wait -n || true; running=$((running - 1)); fi
done
wait || true

# ---- report ---------------------------------------------------------------------------------
fail=$build_fail
printf '\n%-18s %-8s %12s %9s %6s %6s %6s %12s\n' harness result execs exec/s cov ft seeds corpus
for h in "${harnesses[@]}"; do
  if [ -z "${built[$h]:-}" ]; then
    printf '%-18s %-8s\n' "$h" "NOBUILD"; continue
  fi
  log="$build/logs/$h.log"
  rc=$(cat "$log.rc" 2>/dev/null || echo 99)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  last=$(grep -E '^#[0-9]+.*cov: [0-9]+' "$log" | tail -1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corpus=$(sed -n 's/.* corp: \([0-9]*\/[0-9]*[a-zA-Z]*\).*/\1/p' <<<"$last")
  seeds=$(find "$fuzz_dir/corpus/$h" -type f 2>/dev/null | wc -l)
  result=ok
  if [ "$rc" != 0 ] || grep -qE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|invariant broken' "$log" \
     || [ -n "$(ls -A "$build/artifacts/$h" 2>/dev/null)" ]; then
    result="FAIL($rc)"; fail=1
  fi
  printf '%-18s %-8s %12s %9s %6s %6s %6s %12s\n' "$h" "$result" "${execs:-?}" "${speed:-?}" \
    "${cov:-?}" "${ft:-?}" "$seeds" "${corpus:-?}"
done
if [ "$fail" -ne 0 ]; then
  echo; echo "FAILED: see $build/logs/ and $build/artifacts/" >&2
  exit 1
fi
