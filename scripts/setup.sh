#!/usr/bin/env bash
# scripts/setup.sh: install what is missing (Debian 12, as root), build, then
#   reference  reproduce the paper's figures into results/ (runs, figures, report.md)
#   test       run the whole test suite (strict warnings as errors, then ASan+UBSan, then
#              valgrind memcheck, then each fuzz harness over its seed corpus)
#   deps       only install what is missing (both lists below)
# Usage: bash scripts/setup.sh reference|test|deps
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(build-essential cmake pkg-config libgsl-dev libinih-dev libcjson-dev
          libudunits2-dev libcmocka-dev gnuplot-nox valgrind
          openmpi-bin libopenmpi-dev)   # MPI: mpirun -n N mft run (docs/cluster.md)
# the test command also fuzzes (briefly) with clang's libFuzzer
FUZZ_PACKAGES=(clang libclang-rt-14-dev)
JOBS=$(nproc 2>/dev/null || echo 2)

install_missing() { # [extra packages...]
    local missing=()
    for p in "${PACKAGES[@]}" "$@"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
            missing+=("$p")
    done
    if ((${#missing[@]})); then
        echo "setup: installing ${missing[*]}"
        if [ "$(id -u)" -ne 0 ]; then
            echo "setup: these Debian packages are missing and installing them needs root" >&2
            exit 1
        fi
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq --no-install-recommends "${missing[@]}"
    fi
}

build() { # build DIR [cmake options...]
    local dir=$1; shift
    cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null
    cmake --build "$dir" -j "$JOBS"
}

case "${1:-}" in
reference)
    install_missing
    build build
    ./build/mft paper --force -o results   # --force: a second set-up replaces the results
    ;;
test)
    install_missing "${FUZZ_PACKAGES[@]}"
    build build -DMFT_WERROR=ON
    (cd build && ctest --output-on-failure -j "$JOBS")
    echo "setup: the same suite under AddressSanitizer + UndefinedBehaviorSanitizer"
    build build-asan -DMFT_WERROR=ON -DMFT_SANITIZE=ON
    (cd build-asan && ctest --output-on-failure -j "$JOBS")
    echo "setup: the library's tests and the command under valgrind memcheck"
    bash tests/valgrind.sh build
    echo "setup: every parser's fuzz harness once over its seed corpus (fuzz/README.md)"
    MFT_FUZZ_BUILD="$PWD/build-fuzz" bash fuzz/run.sh 0
    ;;
deps)
    install_missing "${FUZZ_PACKAGES[@]}"
    ;;
*)
    echo "usage: bash scripts/setup.sh reference|test|deps" >&2
    exit 2
    ;;
esac
