#!/usr/bin/env bash
# tests/run_resume.sh MFT SOURCE_DIR: `mft run` interrupted by SIGTERM keeps its finished units
# in DIR.resume/, `--resume` computes only the rest and gives the files of an uninterrupted run;
# a leftover is refused without --resume, a changed scenario is refused with it, and a second
# run on a work folder in use is refused.
source "$(dirname "$0")/run_lib.sh"
S=(examples/paper/sigma5.ini --set surface.side=5mm --set surface.realizations=30)
"$MFT" run "${S[@]}" -q -o "$tmp/ref" || { echo "the reference run failed"; exit 1; }

"$MFT" run "${S[@]}" -o "$tmp/res" 2>"$tmp/term.err" &
pid=$!
check "units are kept while it runs" wait_units "$tmp/res.resume" 2 $pid
kill -TERM $pid
wait $pid
check "SIGTERM: exit status 1" [ $? -eq 1 ]
check "SIGTERM: says so" contains "$tmp/term.err" "interrupted after"
check "SIGTERM: says where the cycles are" contains "$tmp/term.err" \
    "finished cycles are kept in $tmp/res.resume: run again with --resume"
check "SIGTERM: no output folder" [ ! -e "$tmp/res" ]
n=$(units_in "$tmp/res.resume")
inodes "$tmp/res.resume" >"$tmp/inodes"

"$MFT" run "${S[@]}" -q -o "$tmp/res" 2>"$tmp/left.err"
check "a leftover without --resume: exit 1" [ $? -eq 1 ]
check "a leftover without --resume: the ways out" contains "$tmp/left.err" \
    "holds $n finished unit(s) of an interrupted run: add --resume to compute only the rest, or --force to discard them"
"$MFT" run "${S[@]}" -q -o "$tmp/res" --resume --set protocol.velocity_factor=0.7 2>"$tmp/changed.err"
check "--resume on a changed scenario: exit 1" [ $? -eq 1 ]
check "--resume on a changed scenario: names the key" contains "$tmp/changed.err" \
    "scenario.protocol.velocity_factor differs"
check "refusals leave the units" [ "$(units_in "$tmp/res.resume")" -eq "$n" ]

"$MFT" run "${S[@]}" -o "$tmp/res" --resume 2>"$tmp/resume.err"
check "--resume: exit 0" [ $? -eq 0 ]
check "--resume: counts what was done" contains "$tmp/resume.err" \
    "resuming: $((4 * n)) of 120 cycles already done"
check "--resume: the files of the uninterrupted run" same_tree "$tmp/ref" "$tmp/res"
check "--resume: finished units not computed again" same_inodes "$tmp/inodes" "$tmp/res"
check "--resume: the work folder is gone" [ ! -e "$tmp/res.resume" ]
check "progress: rate and time left" contains "$tmp/resume.err" "cycles/s"

"$MFT" run "${S[@]}" -q -o "$tmp/fresh" --resume 2>"$tmp/fresh.err"
check "--resume with nothing to resume: an ordinary run" same_tree "$tmp/ref" "$tmp/fresh"
check "--resume with nothing to resume: says nothing about resuming" \
    bash -c "! grep -q resuming '$tmp/fresh.err'"

"$MFT" run "${S[@]}" -q -o "$tmp/busy" 2>/dev/null &
pid=$!
wait_units "$tmp/busy.resume" 1 $pid
"$MFT" run "${S[@]}" -q -o "$tmp/busy" --resume 2>"$tmp/busy.err"
check "a work folder in use: exit 1" [ $? -eq 1 ]
check "a work folder in use: says so" contains "$tmp/busy.err" "another mft run is working in"
kill -TERM $pid
wait $pid
finish
