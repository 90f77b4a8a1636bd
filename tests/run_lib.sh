# tests/run_lib.sh: what the shell tests of `mft run` share (sourced; arguments MFT SOURCE_DIR).
# Every check prints ok/FAILED; `finish` prints the count and fails the test on any failure.
set -uo pipefail
MFT=$1
cd "$2"
tmp=$(mktemp -d /tmp/mft_sh_XXXXXX)
trap 'rm -rf "$tmp"' EXIT
checks=0 failures=0

check() { # DESCRIPTION COMMAND...: the command must succeed
    checks=$((checks + 1))
    if "${@:2}"; then echo "ok: $1"; else echo "FAILED: $1"; failures=$((failures + 1)); fi
}
contains() { grep -qF -- "$2" "$1" || { echo "  '$1' lacks '$2':"; sed 's/^/  | /' "$1"; false; }; }
same_tree() { diff -r "$1" "$2" >/dev/null || { diff -rq "$1" "$2" | head -5; false; }; }
units_in() { find "$1" -maxdepth 1 -name '*.unit' 2>/dev/null | wc -l; }
# wait_units WORK N PID: until WORK holds N unit files (true), or PID ended / 60 s (false)
wait_units() {
    for _ in $(seq 600); do
        [ "$(units_in "$1")" -ge "$2" ] && return 0
        kill -0 "$3" 2>/dev/null || return 1
        sleep 0.1
    done
    return 1
}
# inodes WORK: "name inode" of the curve files of the finished units (those with a .unit file)
inodes() {
    for u in "$1"/*.unit; do
        for f in "${u%.unit}"_*.csv; do echo "$(basename "$f") $(stat -c %i "$f")"; done
    done | sort
}
# same_inodes LIST DIR: every file of LIST is in DIR/curves with the same inode (a hard link
# made at assembly: the file was not written again)
same_inodes() {
    [ -s "$1" ] || { echo "  no finished unit recorded"; return 1; }
    while read -r name ino; do
        [ "$(stat -c %i "$2/curves/$name")" = "$ino" ] || { echo "  $name was rewritten"; return 1; }
    done <"$1"
}
finish() {
    echo "$((checks - failures)) passed, $failures failed"
    [ "$failures" -eq 0 ]
}
