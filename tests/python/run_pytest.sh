#!/usr/bin/env bash
# run_pytest.sh PYTHON TEST_FILE: one pytest file of tests/python. Exit 77 (ctest: skipped,
# with the reason on stdout) when the interpreter has no pytest or numpy; else pytest's.
set -euo pipefail
python=$1
test_file=$2
for module in pytest numpy; do
  if ! "$python" -c "import $module" 2>/dev/null; then
    echo "SKIP: $python has no $module (Debian: python3-pytest python3-numpy; deploy/setup)"
    exit 77
  fi
done
# -p no:cacheprovider: write nothing into the source tree.
exec "$python" -m pytest -q -p no:cacheprovider -rs "$test_file"
