#!/usr/bin/env bash
# The Debian package as a user gets it: deploy/package builds it (portable, no
# -march=native), then it is unpacked into a throwaway root and checked from outside the
# source tree: Depends names installed Debian packages and covers every library the
# binaries link, nothing points back at the build, every binary prints the version and
# commit, the systemd units verify (systemd-analyze, with a broken unit as the negative
# control), and the installed `softarm train` trains a short run that finds its children
# and DDS profiles without the build folder.
#
# usage: package_test.sh SOURCE_DIR
set -euo pipefail
src=$(cd "$1" && pwd)
work=$(mktemp -d /tmp/softarm_pkg_XXXXXX)
cleanup() { [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"; }
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  exit 1
}
for tool in dpkg-deb dpkg-shlibdeps cpack; do
  command -v "$tool" >/dev/null || { echo "SKIP: $tool is not installed"; exit 77; }
done

deb=$("$src/deploy/package") || fail "deploy/package failed"
[[ -f "$deb" ]] || fail "no package at '$deb'"
build_dir=$(dirname "$deb")
echo "package: $deb ($(du -k "$deb" | cut -f1) KiB)"

# Portable: the package build never used -march=native, and used the baseline.
grep -rq --include=flags.make -e '-march=native' "$build_dir"/libs "$build_dir"/services &&
  fail "the package build compiled with -march=native"
grep -rq --include=flags.make -e '-march=x86-64-v3' "$build_dir"/libs ||
  fail "the package build did not use the x86-64-v3 baseline"

# Depends: real, installed Debian packages covering the DDS vendors and protobuf.
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
for lib in libfastrtps libddsc libprotobuf libspdlog; do
  grep -q "$lib" <<<"$depends" || fail "Depends does not name $lib"
done
# apt resolves Depends (virtual packages included) against what is installed: installing
# the package here would need nothing else.
apt-get install -s "$deb" >"$work/apt.out" 2>&1 || fail "apt cannot install it: $(cat "$work/apt.out")"
grep '^Inst ' "$work/apt.out" | grep -v '^Inst softarm ' | grep -q . &&
  fail "installing would pull more packages: $(grep '^Inst ' "$work/apt.out")"
grep -q '^Inst softarm ' "$work/apt.out" || fail "apt would not install it: $(cat "$work/apt.out")"

root="$work/root"
dpkg-deb -x "$deb" "$root"
for f in usr/bin/softarm usr/bin/softarm-learner usr/bin/softarm-worker usr/bin/softarm-evaluator usr/bin/softarm-rig \
  usr/share/softarm/dds/cyclonedds.xml usr/share/softarm/dds/fastdds.xml \
  usr/lib/systemd/system/softarm-learner@.service usr/lib/systemd/system/softarm-worker@.service \
  usr/lib/systemd/system/softarm-evaluator@.service usr/share/doc/softarm/README.md \
  usr/share/doc/softarm/operations.md usr/share/doc/softarm/examples/default.conf \
  usr/share/doc/softarm/examples/paper.conf usr/share/doc/softarm/examples/myrun.conf \
  usr/share/doc/softarm/examples/softarm-dashboard.json \
  usr/share/softarm/rig/sample_driver.py usr/share/softarm/rig/hidden_arm.conf; do
  [[ -e "$root/$f" ]] || fail "the package lacks /$f"
done
for b in "$root"/usr/bin/*; do
  ldd "$b" | grep -q "not found" && fail "$(basename "$b") links a library that is not found"
  readelf -d "$b" | grep -qE 'R(UN)?PATH' && fail "$(basename "$b") carries an rpath"
  strings "$b" | grep -qF "$build_dir" && fail "$(basename "$b") refers to the build folder"
  line=$(env -i "$b" --version) || fail "$(basename "$b") --version failed"
  [[ "$line" =~ ^$(basename "$b")\ [0-9]+\.[0-9]+\.[0-9]+\ \(git\ [0-9a-f]+ ]] ||
    fail "unexpected version line: $line"
done
echo "version: $(env -i "$root/usr/bin/softarm" --version)"
# The Python package imports from the unpacked tree with Debian's interpreter alone.
py_dir="$root/usr/lib/python3/dist-packages"
[[ -f "$py_dir/softarm/__init__.py" ]] || fail "the package lacks the Python package softarm"
for so in "$py_dir"/softarm/_core*.so; do
  ldd "$so" | grep -q "not found" && fail "$(basename "$so") links a library that is not found"
  readelf -d "$so" | grep -qE 'R(UN)?PATH' && fail "$(basename "$so") carries an rpath"
done
py_line=$(cd "$work" && env -i PYTHONPATH="$py_dir" /usr/bin/python3 -c \
  'import softarm; print(softarm.__version__, softarm.fk([160] * 6)[2])') ||
  fail "import softarm from the package failed"
[[ "$py_line" == "$(env -i "$root/usr/bin/softarm" --version | cut -d' ' -f2) 340.0" ]] ||
  fail "unexpected softarm from Python: $py_line"
echo "python: softarm $py_line"
# The example configuration is what this very binary prints, and loads back.
cmp -s "$root/usr/share/doc/softarm/examples/default.conf" \
  <(env -i "$root/usr/bin/softarm" config --preset default) ||
  fail "examples/default.conf differs from softarm config --preset default"
env -i "$root/usr/bin/softarm" config --config "$root/usr/share/doc/softarm/examples/myrun.conf" \
  >/dev/null || fail "examples/myrun.conf does not load"

# systemd units verify clean, pointed at the unpacked binaries.
if command -v systemd-analyze >/dev/null; then
  units="$work/units"
  mkdir -p "$units"
  for u in "$root"/usr/lib/systemd/system/*.service; do
    sed "s|/usr/bin/|$root/usr/bin/|" "$u" >"$units/$(basename "$u")"
  done
  (cd "$units" && systemd-analyze verify ./softarm-learner@run1.service \
    ./softarm-evaluator@run1.service ./softarm-worker@0.service) >"$work/verify.out" 2>&1 ||
    fail "systemd-analyze verify failed: $(cat "$work/verify.out")"
  [[ -s "$work/verify.out" ]] && fail "systemd-analyze verify complained: $(cat "$work/verify.out")"
  # Negative control: the same check catches a broken unit.
  sed 's/^Restart=on-failure/Restart=sometimes/' "$units/softarm-learner@.service" \
    >"$units/broken@.service"
  (cd "$units" && systemd-analyze verify ./broken@x.service) >"$work/broken.out" 2>&1 || true
  [[ -s "$work/broken.out" ]] || fail "systemd-analyze verify did not notice a broken unit"
  echo "systemd-analyze verify: 3 units clean"
else
  echo "note: systemd-analyze not installed, units not verified"
fi

# The installed softarm trains from outside the source tree, with only the package's files.
cd "$work"
set +e
env -i PATH=/usr/bin:/bin HOME="$work" "$root/usr/bin/softarm" train --run.id pkg \
  --run.root "$work/runs" --train.workers 1 --train.budget_seconds 25 --no-plots --quiet \
  >"$work/train.out" 2>&1
rc=$?
set -e
result=$(grep -o 'result=[a-z]*' "$work/train.out" | tail -1)
echo "installed softarm train: exit $rc, $result"
[[ "$result" == result=goal || "$result" == result=budget ]] ||
  fail "unexpected outcome: $(tail -20 "$work/train.out")"
[[ -s "$work/runs/pkg/best_policy.pb" ]] || fail "no best policy written: $(tail -20 "$work/train.out")"
ls "$work/runs/pkg/checkpoints/"learner-*.ckpt >/dev/null 2>&1 || fail "no learner checkpoint"
echo "ok: the package installs, verifies and trains outside the source tree"
