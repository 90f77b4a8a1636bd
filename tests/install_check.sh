#!/usr/bin/env bash
# tests/install_check.sh BUILD_DIR: installs into a temporary prefix, then builds and runs a
# program against the installed library through pkg-config (shared and static).
set -euo pipefail
build=$1
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" >/dev/null
pc_dir=$(dirname "$(find "$prefix" -name mft.pc)")
cat >"$prefix/use.c" <<'C'
#include <mft/mft.h>
#include <stdio.h>
int main(void) {
    mft_jkr_scales s;
    if (mft_jkr_scales_compute(0.07, 0.83e6, 0.037, &s) != MFT_OK) return 1;
    printf("mft %s EAH %.10f\n", mft_version(), mft_jkr_eah_bar());
    return 0;
}
C
export PKG_CONFIG_PATH=$pc_dir
cc ${CFLAGS:-} "$prefix/use.c" $(pkg-config --cflags --libs mft) -Wl,-rpath,"$prefix/lib" -o "$prefix/use"
out=$("$prefix/use")
echo "$out"
[[ $out == *"EAH 0.7722405329"* ]]
cc ${CFLAGS:-} "$prefix/use.c" $(pkg-config --cflags mft) "$prefix"/lib*/libmft.a \
    $(pkg-config --libs --static mft | sed 's/-lmft//') -o "$prefix/use_static"
"$prefix/use_static" | grep -q "EAH 0.7722405329"
echo "install_check: shared and static builds against the installed mft work"
