#!/usr/bin/env bash
# The floors check: every `#include "libs/<a>/..."` or `#include "services/<a>/..."` in
# a file under libs/<x> or services/<x> must name a folder on a lower floor than x's,
# the floors being the table under "## Floors" in docs/architecture.md (so the document
# and the code cannot drift apart). A folder missing from the table fails too.
#
# Usage: check_floors.sh ROOT     0: clean; 1: one line per offending include on stdout
#        check_floors.sh --self-test   checks the checker on two small made-up trees
set -euo pipefail

check() {
  local root=$1 doc=$1/docs/architecture.md
  declare -A floor=()
  local line n folder
  # Rows of the floors table: | N | `libs/a`, `services/b` | job |
  while IFS= read -r line; do
    n=$(cut -d'|' -f2 <<<"$line" | tr -d ' ')
    for folder in $(cut -d'|' -f3 <<<"$line" | grep -o '`[^`]*`' | tr -d '`'); do
      floor[$folder]=$n
    done
  done < <(awk '/^## Floors/ {on = 1; next} /^## / {on = 0} on && /^\| *[0-9]+ *\|/' "$doc")
  if [[ ${#floor[@]} -eq 0 ]]; then
    echo "$doc: no floors table under '## Floors'"
    return 1
  fi

  local bad=0 checked=0 dir self file hit rest lineno target
  for dir in "$root"/libs/*/ "$root"/services/*/; do
    [[ -d $dir ]] || continue
    self=${dir#"$root"/}
    self=${self%/}
    if [[ -z ${floor[$self]+x} ]]; then
      echo "$self has no floor in docs/architecture.md"
      bad=$((bad + 1))
      continue
    fi
    while IFS= read -r hit; do
      [[ -n $hit ]] || continue
      # Parameter expansion and [[ =~ ]], not cut/sed: no process per include.
      file=${hit%%:*}
      rest=${hit#*:}
      lineno=${rest%%:*}
      [[ ${rest#*:} =~ \"((libs|services)/[a-z0-9_]+)/ ]] || continue
      target=${BASH_REMATCH[1]}
      [[ $target == "$self" ]] && continue
      checked=$((checked + 1))
      if [[ -z ${floor[$target]+x} ]]; then
        echo "${file#"$root"/}:$lineno: $self includes $target, which has no floor"
        bad=$((bad + 1))
      elif ((floor[$target] >= floor[$self])); then
        echo "${file#"$root"/}:$lineno: $self (floor ${floor[$self]}) includes $target" \
             "(floor ${floor[$target]}); a floor uses only the floors below it"
        bad=$((bad + 1))
      fi
    done < <(grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"(libs|services)/[a-z0-9_]+/' \
               --include='*.h' --include='*.cc' --include='*.in' "$dir" || true)
  done
  echo "floors: $checked includes between folders checked, $bad problems"
  ((bad == 0))
}

# In a subshell, so that the made-up tree goes with it.
self_test() (
  local tmp
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  mkdir -p "$tmp/docs" "$tmp/libs/low" "$tmp/libs/high"
  printf '# A\n\n## Floors\n\n| floor | folder | job |\n|---|---|---|\n| 0 | `libs/low` | x |\n| 1 | `libs/high` | `y` |\n\n## Next\n\n| 0 | `libs/high` | z |\n' \
    >"$tmp/docs/architecture.md"
  echo '#include "libs/low/a.h"' >"$tmp/libs/high/b.cc"
  echo '#include "libs/high/b.h"  // same folder' >"$tmp/libs/high/c.cc"
  if ! check "$tmp" >/dev/null; then
    echo "self-test: a clean tree was refused"
    return 1
  fi
  echo '  #include "libs/high/b.h"' >"$tmp/libs/low/a.cc"
  local out
  if out=$(check "$tmp"); then
    echo "self-test: an upward include was not caught"
    return 1
  fi
  if ! grep -q '^libs/low/a.cc:1: libs/low (floor 0) includes libs/high (floor 1)' <<<"$out"; then
    echo "self-test: unexpected report: $out"
    return 1
  fi
  mkdir -p "$tmp/libs/new"
  rm "$tmp/libs/low/a.cc"
  if out=$(check "$tmp") || ! grep -q '^libs/new has no floor' <<<"$out"; then
    echo "self-test: a folder without a floor was not reported: $out"
    return 1
  fi
  echo "self-test: ok"
)

if [[ ${1:-} == --self-test ]]; then
  self_test
else
  check "${1:?usage: check_floors.sh ROOT | --self-test}"
fi
