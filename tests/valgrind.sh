#!/usr/bin/env bash
# tests/valgrind.sh BUILD_DIR: the library's tests and the mft command under valgrind memcheck;
# any memory error or leak (definite, indirect or possible) fails. tests/valgrind.supp lists
# the suppressions (UDUNITS-2's unit database, libgomp's thread pool) and why. The tests that
# start other processes (test_cli, test_bad_input, run_resume) are covered by running the
# command here. mpirun (mpi_run) is not run under valgrind: OpenMPI's own allocations, never
# freed, and its shared-memory transport would drown mft's in reports; the MPI driver's code
# runs under ASan+UBSan instead (ctest mpi_run in build-asan).
set -uo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$(dirname "$0")/.." && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
vg=(valgrind --quiet --leak-check=full --num-callers=40 --error-exitcode=99
    --errors-for-leak-kinds=definite,indirect,possible --show-leak-kinds=definite,indirect,possible
    --suppressions="$src/tests/valgrind.supp")

# check LABEL EXPECTED_EXIT COMMAND...: memcheck clean and the command's own exit as expected
check() {
    local label=$1 want=$2; shift 2
    "${vg[@]}" "$@" >"$out/$label.log" 2>&1
    local rc=$?
    if [ "$rc" -eq "$want" ]; then
        echo "valgrind: $label clean"
    else
        echo "valgrind: $label FAILED (exit $rc, expected $want)"
        tail -40 "$out/$label.log"
        touch "$out/failed"
    fi
}

lane() { for t in "$@"; do [ -x "$build/tests/$t" ] && check "$t" 0 "$build/tests/$t"; done; }
cd "$src"
# two lanes for two cores, the longest tests apart
lane test_contact test_scenario test_jkr test_fit &
lane test_muller test_extremes test_surface test_run test_path_table test_output test_memory &
wait
check mft_run_smooth 0 "$build/mft" run examples/paper/smooth.ini -q -o "$out/smooth"
check mft_run_rough 0 "$build/mft" run examples/paper/sigma5.ini -q -o "$out/rough" \
    --set surface.side="4 mm" --set surface.realizations=2
check mft_surface 0 "$build/mft" surface examples/paper/sigma10.ini -q -o "$out/s.csv"
check mft_plot_scripts 0 "$build/mft" plot --scripts-only "$out/rough"
check mft_bad_scenario 1 "$build/mft" run examples/paper/smooth.ini -q -o "$out/bad" \
    --set indenter.radius="3 N"
if [ -e "$out/failed" ]; then
    echo "valgrind: memcheck found errors"
    exit 1
fi
echo "valgrind: all clean"
