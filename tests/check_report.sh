#!/usr/bin/env bash
# Opens DIR/report.html in headless Chromium, checks that the tables, plots and renders are in the
# rendered DOM, and saves a screenshot as DIR/report.png.
set -euo pipefail
dir=$1
report="$dir/report.html"
[ -f "$report" ] || { echo "check_report: $report does not exist"; exit 1; }
browser=$(command -v chromium || command -v chromium-browser || true)
[ -n "$browser" ] || { echo "check_report: chromium is not installed (scripts/setup.sh installs it)"; exit 1; }
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
       --disable-component-update --disable-sync --user-data-dir="$profile")
dom=$(timeout 120 "$browser" "${flags[@]}" --dump-dom "file://$(realpath "$report")" 2>/dev/null)
tables=$(grep -o '<table class="paper-table"' <<<"$dom" | wc -l)
plots=$(grep -o '<svg class="plot"' <<<"$dom" | wc -l)
series=$(grep -o '<polyline class="series"' <<<"$dom" | wc -l)
renders=$(grep -o '<img class="render"' <<<"$dom" | wc -l)
rows=$(grep -o '<td class="lt3d">[0-9]' <<<"$dom" | wc -l)
echo "check_report: $tables tables, $plots plots, $series plotted series, $renders renders, $rows harness cells with values"
fail=0
[ "$tables" -ge 8 ] || { echo "check_report: expected at least 8 tables"; fail=1; }
[ "$plots" -ge 3 ] || { echo "check_report: expected at least 3 plots"; fail=1; }
[ "$series" -ge 1 ] || { echo "check_report: the plots hold no data series"; fail=1; }
[ "$renders" -ge 1 ] || { echo "check_report: expected trajectory renders"; fail=1; }
[ "$rows" -ge 1 ] || { echo "check_report: no table cell holds a harness value"; fail=1; }
timeout 120 "$browser" "${flags[@]}" --window-size=1400,3000 --screenshot="$dir/report.png" \
  "file://$(realpath "$report")" >/dev/null 2>&1
[ -s "$dir/report.png" ] && [ "$(head -c 4 "$dir/report.png" | od -An -tx1 | tr -d ' ')" = "89504e47" ] ||
  { echo "check_report: no PNG screenshot written"; fail=1; }
exit $fail
