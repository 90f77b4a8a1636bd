#!/usr/bin/env bash
# bench/bench.sh [--reference] [--paths MODE] [--path-memory MIB] [--repeat R] [N...]: times full cycles on random patterns of N
# caps under a nearly flat lens (R_L = 1000 m), loaded so that almost every cap touches
# (F_max = 2e-4 N per cap): loading curve, elastic unloading and one viscoelastic unloading
# (2 um/s), 1000-point curves, surfaces not written. Reports the median wall time of R runs,
# the peak memory, micro-contacts per second and the pull-off and hysteresis (to compare
# accuracy across versions). --reference integrates every Muller path directly at tolerance
# 1e-13 (the accuracy baseline); --paths (auto, direct, tabulated) and --path-memory are
# passed to mft run (--path-memory 0: the paths always streamed).
# Default N: 1000 10000 100000. RSS/cap is the peak RSS over the caps (the asperity list
# itself is 32 bytes a cap). "visco paths": tabulated or integrated (summary.json's
# muller_paths: a table refused in auto mode makes a run several times slower).
set -euo pipefail
cd "$(dirname "$0")/.."
mft=${MFT:-build/mft}
tol=""
paths=""
mode=""
repeat=3
sizes=()
while [ $# -gt 0 ]; do
    case $1 in
    --reference) tol="--tolerance 1e-13"; mode="--paths direct"; shift ;;
    --paths) mode="--paths $2"; shift 2 ;;
    --path-memory) paths="--path-memory $2"; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    *) sizes+=("$1"); shift ;;
    esac
done
[ ${#sizes[@]} -gt 0 ] || sizes=(1000 10000 100000)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf '| caps | contacts | wall (s, median of %s) | peak RSS (MB) | RSS/cap (B) | contacts/s | pull-off elastic (N) | pull-off visco (N) | H visco (J) | visco paths |\n' "$repeat"
printf '|---|---|---|---|---|---|---|---|---|---|\n'
for n in "${sizes[@]}"; do
    side=$(python3 -c "print(($n / 2e7) ** 0.5)")
    fmax=$(python3 -c "print(2e-4 * $n)")
    cat >"$work/b.ini" <<INI
[material]
reduced_modulus = 0.83 MPa
work_of_adhesion = 0.037 J/m^2
gent_schultz_c = 31
gent_schultz_n = 0.25
[indenter]
radius = 1000 m
[surface]
kind = random
side = $side
density = 2e7 1/m^2
height_mean = 40 um
height_sigma = 2 um
radius_min = 100 um
radius_max = 110 um
[protocol]
max_load = $fmax
velocity = 2 um/s
velocity_factor = 0.8
unloading = elastic, viscoelastic
[output]
curve_points = 1000
write_surfaces = false
INI
    times=()
    rss=0
    for ((r = 0; r < repeat; r++)); do
        /usr/bin/time -f "%e %M" -o "$work/time" "$mft" run "$work/b.ini" -q --force $tol $mode $paths \
            -o "$work/out" >/dev/null
        read -r t m <"$work/time"
        times+=("$t")
        [ "$m" -gt "$rss" ] && rss=$m
    done
    median=$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END{print a[int((NR+1)/2)]}')
    python3 - "$work/out/summary.json" "$n" "$median" "$rss" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); n, t, rss = int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
runs = d["runs"]
el = [r for r in runs if r["unloading"] == "elastic"][0]
ve = [r for r in runs if r["unloading"] == "viscoelastic"][0]
c = el["contacts_at_max"]
print(f"| {n} | {c} | {t:.2f} | {rss/1024:.0f} | {rss*1024/n:.0f} | {c/t:.3g} | {el['pull_off_N']:.12g} | {ve['pull_off_N']:.12g} | {ve['hysteresis_J']:.12g} | {ve['muller_paths']} |")
PY
done
