#!/usr/bin/env bash
# Vendor uPlot into vendor/ from the npm registry, at the version pinned in package.json and
# package-lock.json (integrity-checked by `npm ci`). Run from anywhere:
#   bash crates/rotorstate-live/web/vendor.sh
# Writes vendor/uPlot.iife.min.js, vendor/uPlot.min.css and vendor/uPlot.LICENSE (the names the
# server embeds with include_bytes!). Commit what it writes; node_modules is never kept.
# First time, or to change the version: edit package.json, then `npm install --package-lock-only`
# in this folder to rewrite package-lock.json, then run this script.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cp "$here/package.json" "$here/package-lock.json" "$tmp/"
(cd "$tmp" && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error)
src="$tmp/node_modules/uplot"
mkdir -p "$here/vendor"
cp "$src/dist/uPlot.iife.min.js" "$here/vendor/uPlot.iife.min.js"
cp "$src/dist/uPlot.min.css" "$here/vendor/uPlot.min.css"
cp "$src/LICENSE" "$here/vendor/uPlot.LICENSE"
version="$(node -p "require('$src/package.json').version")"
echo "vendored uPlot $version into $here/vendor:"
ls -l "$here/vendor"
