#!/usr/bin/env bash
# The loop-closing accuracy table: every shared sequence through
# `placerec eval` beside both baselines, each one's JSON and precision-recall
# plot saved in OUT, then one Markdown table on stdout (a row per sequence
# and detector, scripts/accuracy_table.py); tour once more in a shuffled
# order (`placerec eval --shuffle 1`, the row tour-shuffled), and at 640 and
# 480 pixels wide (the rows tour-640 and tour-480).
#
#   scripts/accuracy.sh [OUT]    # OUT: default /tmp/placerec-accuracy
#
# The sequences come from $PLACEREC_DATA (default ../shared/data beside the
# checkout); an absent one is skipped with a message. Needs build/bin/placerec
# (scripts/build.sh) and python3. Exits 1 when an eval fails or no sequence
# is there; the table still shows every sequence that ran.
set -euo pipefail

out=$(realpath -m -- "${1:-/tmp/placerec-accuracy}")
data=${PLACEREC_DATA:-}
if [[ -n $data ]]; then data=$(realpath -m -- "$data"); fi
cd "$(dirname "$0")/.."
data=${data:-$(realpath -m ../shared/data)}
placerec=build/bin/placerec

sequences=(strecha-768/castle-P30 strecha-768/Herz-Jesus-P25 strecha-768/fountain-P11
           strecha-768/tour strecha-768/fleet corridor)

if [[ ! -x $placerec ]]; then
  echo "accuracy: no $placerec: build it first (scripts/build.sh)" >&2
  exit 1
fi
mkdir -p -- "$out"

failed=0
reports=()
# run_eval NAME SEQUENCE [FLAG...]: one eval of every detector, saved as OUT/NAME.json.
run_eval() {
  local name=$1 sequence=$2
  shift 2
  local file="$data/$sequence/sequence.txt"
  if [[ ! -f $file ]]; then
    echo "accuracy: skipping $name: no $file" >&2
    return
  fi
  echo "accuracy: $name" >&2
  # Written aside and moved in whole: a failed eval leaves no OUT/<name>.json.
  if "$placerec" eval --sequence "$file" --baseline sift-ransac --baseline sift-db --explain --json \
       --pr-curve "$out/$name-pr.png" "$@" >"$out/$name.json.partial"; then
    mv -- "$out/$name.json.partial" "$out/$name.json"
    reports+=("$out/$name.json")
  else
    echo "accuracy: eval failed on $name (exit $?)" >&2
    rm -f -- "$out/$name.json.partial" "$out/$name.json"
    failed=1
  fi
}

for sequence in "${sequences[@]}"; do
  run_eval "$(basename "$sequence")" "$sequence"
done
# Tour's photos in another order (seed 1): unrelated places one after
# another, as photos of a fleet may come, not a walk.
run_eval tour-shuffled strecha-768/tour --shuffle 1
# Tour's photos brought down to 640 and 480 pixels wide before SIFT
# (--max-analysis-side): what the parameters chosen on 768x512 photos give
# on smaller frames with fewer keypoints (480 wide: ~890 a frame).
run_eval tour-640 strecha-768/tour --max-analysis-side 640
run_eval tour-480 strecha-768/tour --max-analysis-side 480

if ((${#reports[@]} > 0)); then
  echo "accuracy: JSON and precision-recall plots in $out" >&2
  python3 scripts/accuracy_table.py "${reports[@]}" || failed=1
elif ((failed == 0)); then
  echo "accuracy: no sequence under $data" >&2
  failed=1
fi
exit "$failed"
