#!/usr/bin/env bash
# Builds the browser demo into web/dist/: index.html, mazeflow.js (wasm-bindgen's glue) and
# mazeflow_bg.wasm. Any static file host serves that folder as it is; locally:
#   python3 -m http.server --directory web/dist 8080   (then open http://127.0.0.1:8080)
# Installs what it lacks, once: the wasm32 target, wasm-bindgen-cli at the lockfile's
# wasm-bindgen version, and binaryen's wasm-opt at the version web/package.json pins (npm's
# `binaryen`, a build of binaryen that runs on Node.js). wasm-opt runs on wasm-bindgen's output
# with the features this rustc's wasm32 target emits enabled; an older binaryen (Debian's 108)
# does not understand them and breaks the module. WASM_OPT=0 skips it.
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
if [ "${WASM_OPT:-1}" != 0 ]; then
    if [ ! -x web/node_modules/.bin/wasm-opt ]; then
        (cd web && npm ci --no-audit --no-fund --silent)
    fi
    before=$(stat -c %s "$dist/mazeflow_bg.wasm")
    # -Oz: the module's size is the page's load time; the simulation's hot loops are the same
    # IEEE operations whichever way they are laid out, so the bits stay those of native.
    web/node_modules/.bin/wasm-opt -Oz --enable-bulk-memory --enable-nontrapping-float-to-int \
        --enable-sign-ext --enable-mutable-globals --enable-reference-types --enable-multivalue \
        -o "$dist/mazeflow_bg.opt.wasm" "$dist/mazeflow_bg.wasm"
    mv "$dist/mazeflow_bg.opt.wasm" "$dist/mazeflow_bg.wasm"
    echo "web/build.sh: wasm-opt -Oz: $((before / 1024)) KiB before"
fi
cp web/index.html "$dist/"
raw=$(stat -c %s "$dist/mazeflow_bg.wasm")
gz=$(gzip -9 -c "$dist/mazeflow_bg.wasm" | wc -c)
echo "web/build.sh: $dist/mazeflow_bg.wasm is $((raw / 1024)) KiB, $((gz / 1024)) KiB gzipped"
