#!/usr/bin/env bash
# Builds the browser demo into web/dist/: index.html, mazeflow.js (wasm-bindgen's glue) and
# mazeflow_bg.wasm. Any static file host serves that folder as it is; locally:
#   python3 -m http.server --directory web/dist 8080   (then open http://127.0.0.1:8080)
# Installs what it lacks, once: the wasm32 target, wasm-bindgen-cli at the lockfile's
# wasm-bindgen version. No wasm-opt: Debian's binaryen 108 breaks this wasm-bindgen's output
# (run after it, the page fails in WebAssembly.Table.set; run before, wasm-bindgen panics).
set -euo pipefail
cd "$(dirname "$0")/.."
target=wasm32-unknown-unknown
# Wherever CARGO_TARGET_DIR or cargo's configuration puts the target dir.
target_dir=$(cargo metadata --format-version 1 --no-deps | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')

if command -v rustup >/dev/null && ! rustup target list --installed | grep -qx "$target"; then
    rustup target add "$target"
fi
# The CLI must match the wasm-bindgen crate the lockfile pins, exactly.
version=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
if [ -z "$version" ]; then
    echo "web/build.sh: no wasm-bindgen in Cargo.lock" >&2
    exit 1
fi
if ! wasm-bindgen --version 2>/dev/null | grep -qF " $version"; then
    # Not --locked: the CLI's own lockfile pins a webpki-roots release the registry no longer serves.
    cargo install wasm-bindgen-cli --version "$version"
fi

cargo build --target "$target" --profile web --bin mazeflow
dist=web/dist
rm -rf "$dist"
mkdir -p "$dist"
wasm-bindgen --target web --no-typescript --remove-name-section --remove-producers-section \
    --out-dir "$dist" --out-name mazeflow \
    "$target_dir/$target/web/mazeflow.wasm"
cp web/index.html "$dist/"
raw=$(stat -c %s "$dist/mazeflow_bg.wasm")
gz=$(gzip -9 -c "$dist/mazeflow_bg.wasm" | wc -c)
echo "web/build.sh: $dist/mazeflow_bg.wasm is $((raw / 1024)) KiB, $((gz / 1024)) KiB gzipped"
