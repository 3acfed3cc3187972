#!/usr/bin/env bash
# Time to the precision goal of `softarm train`, over seeds and variants, interleaved so
# that both variants see the same machine load. Prints one line per run and a summary
# (median per variant), machine-readable:
#   run variant=A seed=1 result=goal time_to_precision_goal_s=85.5 env_steps=210048
#   summary variant=A runs=5 goals=5 median_s=85.5 min_s=... max_s=...
# Usage: tests/soak/time_to_goal.sh [--seeds N] [--budget S] [--bin DIR]
#          --variant NAME="FLAGS" [--variant NAME="FLAGS" ...]
# e.g.   tests/soak/time_to_goal.sh --seeds 5 --variant before="--rollout.stagger_episodes false" \
#          --variant after=""
set -euo pipefail
seeds=5 budget=300 bin=build/bin
names=() flags=()
while (($#)); do
  case "$1" in
    --seeds) seeds=$2; shift 2 ;;
    --budget) budget=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --variant) names+=("${2%%=*}"); flags+=("${2#*=}"); shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "time_to_goal.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
((${#names[@]})) || { echo "time_to_goal.sh: give at least one --variant" >&2; exit 2; }
work=$(mktemp -d /tmp/softarm-ttg.XXXXXX)
trap 'rm -rf "$work"' EXIT
declare -A times
for ((seed = 1; seed <= seeds; ++seed)); do
  for i in "${!names[@]}"; do
    name=${names[$i]}
    # shellcheck disable=SC2086  # a variant's flags are words
    out=$("$bin/softarm" train --quiet --run.root "$work" --run.id "ttg_${name}_$seed" \
      --learner.seed "$seed" --rollout.seed "$seed" --train.budget_seconds "$budget" \
      ${flags[$i]} 2>/dev/null || true)
    result=$(sed -n 's/^result=//p' <<<"$out")
    t=$(sed -n 's/^time_to_precision_goal_s=//p' <<<"$out")
    steps=$(sed -n 's/^env_steps=//p' <<<"$out")
    echo "run variant=$name seed=$seed result=${result:-none} time_to_precision_goal_s=${t:-none} env_steps=${steps:-0}"
    [[ "$result" == goal && -n "$t" ]] && times[$name]+="$t "
    rm -rf "${work:?}/ttg_${name}_$seed"
  done
done
for name in "${names[@]}"; do
  read -r -a ts <<<"${times[$name]:-}"
  python3 - "$name" "$seeds" "${ts[@]}" <<'PY'
import statistics, sys
name, runs, ts = sys.argv[1], int(sys.argv[2]), [float(t) for t in sys.argv[3:]]
if ts:
    print(f"summary variant={name} runs={runs} goals={len(ts)} median_s={statistics.median(ts):.1f} "
          f"min_s={min(ts):.1f} max_s={max(ts):.1f}")
else:
    print(f"summary variant={name} runs={runs} goals=0")
PY
done
