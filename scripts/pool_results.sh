#!/usr/bin/env bash
# Pool the sweep tables under OUTDIR (as written by scripts/sweep_all.sh): statistics and figures.
#
# usage: scripts/pool_results.sh OUTDIR [MODE [colmap-holdout stats options...]]
#
# Reads OUTDIR/*/MODE/sweep.csv (MODE: sparsity by default), one capture per table, and
# writes OUTDIR/stats_MODE.json (colmap-holdout stats: per-capture Pearson and Spearman,
# the naive and random-effects pools, power; AUROC with --catastrophic) and the figures
# OUTDIR/figures_MODE/*.png (colmap-holdout plot; skipped with a note without the plot
# extra, matplotlib). Set COLMAP_HOLDOUT to use another executable.
#
# Examples:
#   scripts/pool_results.sh sweeps/
#   scripts/pool_results.sh sweeps/ corruption --catastrophic 10 --x reproj_error_px --x confidence
set -euo pipefail

if [ "$#" -lt 1 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  grep '^# usage:' "$0" | sed 's/^# //' >&2
  exit 2
fi
outdir=$1
mode=${2:-sparsity}
shift $(( $# >= 2 ? 2 : 1 ))
[ -d "$outdir" ] || { echo "pool_results.sh: error: not a folder: $outdir" >&2; exit 2; }
tool=${COLMAP_HOLDOUT:-colmap-holdout}
command -v "$tool" > /dev/null || { echo "pool_results.sh: error: '$tool' not found (activate the venv)" >&2; exit 2; }

tables=()
while IFS= read -r -d '' table; do
  tables+=("$table")
done < <(find "$outdir" -mindepth 3 -maxdepth 3 -path "*/$mode/sweep.csv" -print0 | sort -z)
[ "${#tables[@]}" -gt 0 ] || { echo "pool_results.sh: error: no $outdir/*/$mode/sweep.csv" >&2; exit 2; }

echo "== stats over ${#tables[@]} capture table(s) ($mode)"
"$tool" stats "${tables[@]}" --output "$outdir/stats_$mode.json" --force "$@"
echo "== figures"
if ! "$tool" plot "${tables[@]}" -o "$outdir/figures_$mode" --force; then
  echo "pool_results.sh: no figures (is the plot extra, matplotlib, installed?)" >&2
fi
