#!/usr/bin/env bash
# Builds libmouthpiece, Mouthpiece's C library (crates/mouthpiece-capi), and installs it under
# PREFIX (default: ~/.local): PREFIX/lib/libmouthpiece.so and .a, PREFIX/include/mouthpiece.h and
# PREFIX/lib/pkgconfig/mouthpiece.pc, so that `pkg-config --cflags --libs mouthpiece` finds it
# (with PKG_CONFIG_PATH=PREFIX/lib/pkgconfig where PREFIX is not a system prefix).
# Cargo's output goes to stderr; stdout stays empty.
set -euo pipefail
cd "$(dirname "$0")/.."
prefix=${1:-$HOME/.local}
target=${CARGO_TARGET_DIR:-target}
cargo build --release -p mouthpiece-capi >&2
version=$(sed -n 's/^version = "\(.*\)"$/\1/p' Cargo.toml | head -n 1)
install -d "$prefix/lib/pkgconfig" "$prefix/include"
install -m 644 crates/mouthpiece-capi/include/mouthpiece.h "$prefix/include/"
install -m 755 "$target/release/libmouthpiece.so" "$prefix/lib/"
install -m 644 "$target/release/libmouthpiece.a" "$prefix/lib/"
cat >"$prefix/lib/pkgconfig/mouthpiece.pc" <<PC
prefix=$prefix
libdir=\${prefix}/lib
includedir=\${prefix}/include

Name: mouthpiece
Description: Real-time lip sync: audio in, visemes out
Version: $version
Cflags: -I\${includedir}
Libs: -L\${libdir} -lmouthpiece
# What the Rust standard library needs when linking libmouthpiece.a (pkg-config --static).
Libs.private: -lpthread -ldl -lm
PC
echo "installed libmouthpiece $version under $prefix" >&2
