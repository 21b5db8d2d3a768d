#!/usr/bin/env bash
# Rebuild src/flexarm/report/view/assets/three.bundle.min.js from the npm registry:
# three.js (MIT, licence copied beside the bundle) and its OrbitControls, bundled and
# minified by esbuild into one classic script (window.THREE). The bundle is committed, so
# installing and testing flexarm needs neither Node.js nor the npm registry; run this
# (`make vendor-three`) only to move to another three.js release.
set -euo pipefail
THREE_VERSION="${THREE_VERSION:-0.187.0}"
ESBUILD_VERSION="${ESBUILD_VERSION:-0.28.2}"
here="$(cd "$(dirname "$0")/.." && pwd)"
assets="$here/src/flexarm/report/view/assets"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
npm init -y >/dev/null
npm install --no-audit --no-fund --silent "three@$THREE_VERSION" "esbuild@$ESBUILD_VERSION"
cp "$assets/three-entry.js" entry.js
npx esbuild entry.js --bundle --minify --format=iife --global-name=THREE \
  --legal-comments=none --log-level=warning \
  --banner:js="/* three.js ${THREE_VERSION} (MIT, see LICENSE.three) with OrbitControls; bundled by esbuild $ESBUILD_VERSION for flexarm */" \
  --outfile="$assets/three.bundle.min.js"
cp node_modules/three/LICENSE "$assets/LICENSE.three"
echo "wrote $assets/three.bundle.min.js ($(wc -c < "$assets/three.bundle.min.js") bytes)"
