#!/bin/sh
# Usage: cargo-skeleton.sh SRC DEST
#
# Writes to DEST a copy of the Cargo workspace in SRC that has the real
# manifests and lock file but an empty stub for every target cargo needs to
# find when it reads the manifests (library and binary roots, build scripts,
# benches, tests, examples, and any `path = "*.rs"` a manifest names).
# Building the skeleton compiles every dependency and nothing of the project,
# so the Dockerfile caches that layer until a manifest or Cargo.lock changes.
# .ci/check-deploy runs this same script and checks that cargo accepts the
# result.
set -eu

src=$1
dest=$2
mkdir -p "$dest"
cd "$src"

stub() {
  mkdir -p "$dest/$(dirname "$1")"
  case "$1" in
    */lib.rs) : > "$dest/$1" ;;
    *) echo 'fn main() {}' > "$dest/$1" ;;
  esac
}

cp Cargo.lock "$dest/Cargo.lock"
find . -path ./target -prune -o -name Cargo.toml -print | while read -r manifest; do
  mkdir -p "$dest/$(dirname "$manifest")"
  cp "$manifest" "$dest/$manifest"
  pkg=$(dirname "$manifest")
  for f in "$pkg"/build.rs "$pkg"/src/lib.rs "$pkg"/src/main.rs "$pkg"/src/bin/*.rs \
           "$pkg"/benches/*.rs "$pkg"/tests/*.rs "$pkg"/examples/*.rs; do
    if [ -f "$f" ]; then stub "$f"; fi
  done
  # Targets at explicit paths: `path = "some/where.rs"` in [lib], [[bin]], ...
  sed -n 's/^[[:space:]]*path[[:space:]]*=[[:space:]]*"\([^"]*\.rs\)".*/\1/p' "$manifest" |
    while read -r target; do stub "$pkg/$target"; done
done
