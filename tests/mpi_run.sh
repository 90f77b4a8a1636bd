#!/usr/bin/env bash
# tests/mpi_run.sh MFT SOURCE_DIR: `mpirun -n N mft run` (built with MFT_WITH_MPI) writes the
# files of the serial run, byte for byte, with 2 ranks and with 3 on 2 cores; after a rank is
# killed (kill -9) or the ranks get SIGTERM the finished units are kept and --resume (under mpirun
# or alone) completes the run without computing them again; a unit that fails on a rank fails
# the whole run at once with a message naming the rank, the unit and the cause; and the same
# with each cycle split over the ranks by blocks of asperities (--split).
# The ranks are found as mpirun's children (pgrep -P), and signalled by their pids.
source "$(dirname "$0")/run_lib.sh"
# CI runs as root, which mpirun refuses unless told; containers often forbid the ptrace-based
# single-copy transfers of OpenMPI's shared-memory transport; 3 ranks on 2 cores need
# oversubscription. Every mpirun here is bounded in time: a hang fails the test.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none
export OMP_NUM_THREADS=1
mpi() { timeout 120 mpirun --oversubscribe "$@"; }
# mpi_bg N ARGS...: mpirun in the background, its pid in $pid (the ranks are its children)
mpi_bg() { local n=$1; shift; mpirun --oversubscribe -n "$n" "$@" & pid=$!; }
# wait_bounded PID: its exit status, or 124 after killing it when it takes over 120 s
wait_bounded() {
    for _ in $(seq 1200); do kill -0 "$1" 2>/dev/null || { wait "$1"; return; }; sleep 0.1; done
    kill -KILL "$1"; wait "$1"; return 124
}

S=(examples/paper/sigma5.ini --set surface.side=5mm --set surface.realizations=5
   --set "protocol.max_load=20 mN, 25 mN")
"$MFT" run "${S[@]}" -q -o "$tmp/serial" || { echo "the serial run failed"; exit 1; }
mpi -n 2 "$MFT" run "${S[@]}" -o "$tmp/n2" 2>"$tmp/n2.err"
check "2 ranks: exit 0" [ $? -eq 0 ]
check "2 ranks: the serial run's files" same_tree "$tmp/serial" "$tmp/n2"
check "2 ranks: progress with rate and time left" contains "$tmp/n2.err" "40/40 cycles,"
check "2 ranks: one progress (rank 0's)" [ "$(grep -c '40/40 cycles' "$tmp/n2.err")" -eq 1 ]
mpi -n 3 "$MFT" run "${S[@]}" -q -o "$tmp/n3"
check "3 ranks on 2 cores: exit 0" [ $? -eq 0 ]
check "3 ranks on 2 cores: the serial run's files" same_tree "$tmp/serial" "$tmp/n3"

# a longer run for the interruptions
B=(examples/paper/sigma5.ini --set surface.side=5mm --set surface.realizations=40)
"$MFT" run "${B[@]}" -q -o "$tmp/big" || { echo "the serial run failed"; exit 1; }

mpi_bg 2 "$MFT" run "${B[@]}" -q -o "$tmp/k"
check "killed rank: units are kept while it runs" wait_units "$tmp/k.resume" 3 $pid
victim=$(pgrep -P $pid | tail -1)
kill -KILL "$victim"
wait_bounded $pid
rc=$?
check "killed rank: mpirun fails (not a hang)" [ $rc -ne 0 ] && [ $rc -ne 124 ]
check "killed rank: no output folder" [ ! -e "$tmp/k" ]
n=$(units_in "$tmp/k.resume")
inodes "$tmp/k.resume" >"$tmp/k.inodes"
mpi -n 2 "$MFT" run "${B[@]}" -o "$tmp/k" --resume 2>"$tmp/k.err"
check "killed rank, --resume: exit 0" [ $? -eq 0 ]
check "killed rank, --resume: counts what was done" contains "$tmp/k.err" \
    "resuming: $((4 * n)) of 160 cycles already done"
check "killed rank, --resume: the serial run's files" same_tree "$tmp/big" "$tmp/k"
check "killed rank, --resume: finished units not computed again" same_inodes "$tmp/k.inodes" "$tmp/k"

# sigterm_then_resume WHAT SERIAL_DIR OUT_DIR [MPI_OPTIONS...] -- ARGS...: SIGTERM to every rank
# of `mpirun -n 2 mft run ARGS... MPI_OPTIONS...` once 3 units are kept, as Slurm sends it at a
# time limit (mpirun passes a SIGTERM of its own on only after about a second, by which time
# the run could be over); then `mft run ARGS... --resume` alone (no mpirun) must complete it
# into the serial run's files without computing the kept units again.
sigterm_then_resume() {
    local what=$1 serial=$2 out=$3; shift 3
    local extra=()
    while [ "$1" != "--" ]; do extra+=("$1"); shift; done
    shift
    mpi_bg 2 "$MFT" run "$@" "${extra[@]}" -q -o "$out" 2>"$out.err"
    check "${what:+$what }SIGTERM: units are kept while it runs" wait_units "$out.resume" 3 $pid
    kill -TERM $(pgrep -P $pid)
    wait_bounded $pid
    local rc=$?
    check "${what:+$what }SIGTERM: mpirun fails (not a hang)" [ $rc -ne 0 ] && [ $rc -ne 124 ]
    check "${what:+$what }SIGTERM: no output folder" [ ! -e "$out" ]
    check "${what:+$what }SIGTERM: rank 0 says so" contains "$out.err" "run: interrupted by a signal after"
    check "${what:+$what }SIGTERM: says where the cycles are" contains "$out.err" \
        "finished cycles are kept in $out.resume"
    inodes "$out.resume" >"$out.inodes"
    "$MFT" run "$@" -q -o "$out" --resume
    check "${what:+$what }SIGTERM, --resume alone (no mpirun): exit 0" [ $? -eq 0 ]
    check "${what:+$what }SIGTERM, --resume alone: the serial run's files" same_tree "$serial" "$out"
    check "${what:+$what }SIGTERM, --resume alone: finished units not computed again" \
        same_inodes "$out.inodes" "$out"
}
sigterm_then_resume "" "$tmp/big" "$tmp/t" -- "${B[@]}"

# realization 3 of this lattice has overlapping caps (a real failure; realizations 0-2 are fine)
L=(examples/paper/sigma0.ini --set surface.density=2.8e7 --set surface.height_sigma=8um
   --set surface.side=3mm --set surface.seed=2 --set surface.realizations=8)
mpi -n 2 "$MFT" run "${L[@]}" -q -o "$tmp/f" 2>"$tmp/f.err"
rc=$?
check "failing unit: non-zero exit (not a hang)" [ $rc -ne 0 ] && [ $rc -ne 124 ]
check "failing unit: names rank, unit and cause" \
    grep -qE "mft: run: rank [0-9]: unit r3_F0: surface: lattice caps overlap" "$tmp/f.err"
check "failing unit: one message" [ "$(grep -c 'lattice caps overlap' "$tmp/f.err")" -eq 1 ]
check "failing unit: no output folder" [ ! -e "$tmp/f" ]
check "failing unit: finished units kept" [ "$(units_in "$tmp/f.resume")" -ge 1 ]
check "failing unit: says so" contains "$tmp/f.err" "finished cycles are kept in $tmp/f.resume"
mpi -n 2 "$MFT" run "${L[@]}" -q -o "$tmp/f" --resume --set surface.seed=3 2>"$tmp/f2.err"
check "--resume on a changed scenario under mpirun: refused" [ $? -eq 1 ]
check "--resume on a changed scenario under mpirun: names the key" contains "$tmp/f2.err" \
    "scenario.surface.seed differs"

# each cycle split over the ranks by blocks of asperities (automatic from 10^6 asperities;
# --split here, with blocks of 64 so that ~500 caps make 8 blocks and every rank owns some):
# the serial run with the same blocks, byte for byte
P=(examples/paper/sigma5.ini --set surface.side=5mm --set surface.realizations=3
   --set "protocol.max_load=20 mN, 25 mN" --block-asperities 64)
"$MFT" run "${P[@]}" -q -o "$tmp/p_serial" || { echo "the serial run failed"; exit 1; }
mpi -n 2 "$MFT" run "${P[@]}" --split -o "$tmp/p2" 2>"$tmp/p2.err"
check "split over 2 ranks: exit 0" [ $? -eq 0 ]
check "split over 2 ranks: says so" contains "$tmp/p2.err" \
    "each cycle split over 2 ranks (500 asperities, blocks of 64)"
check "split over 2 ranks: the serial run's files" same_tree "$tmp/p_serial" "$tmp/p2"
mpi -n 3 "$MFT" run "${P[@]}" --split -q -o "$tmp/p3"
check "split over 3 ranks on 2 cores: the serial run's files" same_tree "$tmp/p_serial" "$tmp/p3"
mpi -n 2 "$MFT" run "${P[@]}" --split --path-memory 0 -q -o "$tmp/p2s"
check "split over 2 ranks, Muller paths streamed: the serial run's files" \
    same_tree "$tmp/p_serial" "$tmp/p2s"
# a failing unit fails every rank together, with one message
mpi -n 2 "$MFT" run "${L[@]}" --split -q -o "$tmp/pf" 2>"$tmp/pf.err"
rc=$?
check "split, failing unit: non-zero exit (not a hang)" [ $rc -ne 0 ] && [ $rc -ne 124 ]
check "split, failing unit: names the unit and cause" \
    contains "$tmp/pf.err" "mft: run: unit r3_F0: surface: lattice caps overlap"
check "split, failing unit: one message" [ "$(grep -c 'lattice caps overlap' "$tmp/pf.err")" -eq 1 ]
check "split, failing unit: no output folder" [ ! -e "$tmp/pf" ]
check "split, failing unit: finished units kept" [ "$(units_in "$tmp/pf.resume")" -eq 3 ]
# SIGTERM to every rank mid-run; --resume (alone, same blocks) completes it
PB=(examples/paper/sigma5.ini --set surface.side=5mm --set surface.realizations=40
    --block-asperities 64)
"$MFT" run "${PB[@]}" -q -o "$tmp/pb_serial" || { echo "the serial run failed"; exit 1; }
sigterm_then_resume "split," "$tmp/pb_serial" "$tmp/pt" --split -- "${PB[@]}"
finish
