#!/usr/bin/env bash
# Render index.html of `hybridroute report` in a real headless browser and save screenshots to look at.
# Not run in CI (CI has no chromium). On Debian: apt-get update && apt-get install -y chromium
#
#   bench/check_report_html.sh [SPEC_PATH...]        (default: specs/ plus a broken and a missed spec)
#
# Prints where the report and the screenshots are; the script fails when chromium cannot render
# the page or the page references anything outside itself.
set -euo pipefail
cd "$(dirname "$0")/.."
HR=${HYBRIDROUTE:-/work/venv/bin/hybridroute}
work=$(mktemp -d)
out="$work/report"
if [ "$#" -eq 0 ]; then
  # the shipped specs, plus two that must show up as failures: an unreadable one and a missed expectation
  mkdir -p "$work/specs"
  cp specs/*.yaml "$work/specs/"
  printf 'hybridroute: 1\nname: broken\ncoordinates: [x, theta]\n' > "$work/specs/broken.yaml"
  sed -e 's/^name: slip$/name: slip_missed/' -e '/^expect:/,$d' specs/slip.yaml > "$work/specs/slip_missed.yaml"
  printf 'expect:\n  period: {value: 0.36, rtol: 1e-6}\n  Lambda1: 2\n' >> "$work/specs/slip_missed.yaml"
  set -- "$work/specs"
fi
set +e
"$HR" report "$@" --out "$out" --jobs 2
rc=$?
set -e
echo "report exit code: $rc"
if grep -Eo '(src|href)="(https?:)?//[^"]*"' "$out/index.html"; then
  echo "index.html references external resources" >&2
  exit 1
fi
for width in 1280 800; do
  shot="$work/report_${width}.png"
  chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking \
    --disable-component-update --disable-sync --user-data-dir="$(mktemp -d)" \
    --screenshot="$shot" --window-size="$width,2000" "file://$out/index.html" 2>/dev/null
  test -s "$shot"
  echo "screenshot: $shot"
done
echo "report: $out"
