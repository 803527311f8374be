#!/usr/bin/env bash
# The Debian package (issue 24, item 2): cpack builds vrl_<version>_amd64.deb from the build
# folder, apt installs it, `vrl study table1` runs from /usr/bin and the Python package imports
# from /usr, then apt removes it again and nothing of it is left. Skipped (77) without root, and
# when a vrl package is installed already: the test never replaces a user's own.
#
#   deb_test.sh BUILD_DIR
set -euo pipefail
build=$(realpath "$1")
fail() { echo "FAIL: $*"; exit 1; }
[ "$(id -u)" = 0 ] || { echo "SKIP: installing a package needs root"; exit 77; }
# one package test on the machine at a time (two copies of the suite at once install the same
# package): the second waits for the first's removal
exec 9> /var/lock/vrl-deb-test.lock
flock -w 600 9 || fail "another vrl package test held /var/lock/vrl-deb-test.lock for 600 s"
if dpkg-query -W -f='${Status}' vrl 2>/dev/null | grep -q "install ok installed"; then
  echo "SKIP: a vrl package is installed already; the test does not replace it"
  exit 77
fi
tmp=$(mktemp -d /tmp/vrl-deb-XXXXXX)
installed=0
cleanup() {
  if [ "$installed" = 1 ]; then apt-get remove -y vrl > "$tmp/remove.log" 2>&1 || cat "$tmp/remove.log"; fi
  rm -rf "$tmp"
}
trap cleanup EXIT

(cd "$build" && cpack -B "$tmp/pkg") > "$tmp/cpack.log" 2>&1 || fail "cpack: $(tail -20 "$tmp/cpack.log")"
deb=$(ls "$tmp"/pkg/vrl_*_amd64.deb 2>/dev/null | head -1)
[ -n "$deb" ] || fail "cpack made no vrl_<version>_amd64.deb: $(ls "$tmp/pkg")"
info=$(dpkg-deb -f "$deb" Package Version Architecture Depends)
for want in "Package: vrl" "Architecture: amd64" "libmujoco" "libprotobuf" "libzmq" "gnuplot" "python3-numpy"; do
  grep -q -- "$want" <<< "$info" || fail "the package's control lacks '$want': $info"
done
dpkg-deb -c "$deb" > "$tmp/contents.txt"
grep -q "\./usr/share/vrl/models/arm_pole.xml" "$tmp/contents.txt" || fail "the package has no /usr/share/vrl/models"

DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "$deb" > "$tmp/apt.log" 2>&1 \
  || fail "apt-get install: $(tail -20 "$tmp/apt.log")"
installed=1
[ -x /usr/bin/vrl ] || fail "no /usr/bin/vrl after the install"
cd "$tmp"
/usr/bin/vrl study table1 --seeds 1 --max-trials 30 --out "$tmp/study" --quiet > study.out 2>&1 || fail "vrl study from /usr/bin: $(cat study.out)"
[ -s "$tmp/study/table1.json" ] || fail "the study wrote no table1.json"
env -u PYTHONPATH /usr/bin/python3 -c "import vrl, sys; assert vrl.__file__.startswith('/usr/lib/'), vrl.__file__; vrl.make('real').reset(seed=1)" \
  || fail "the Python package from /usr"
apt-get remove -y vrl > "$tmp/remove.log" 2>&1 || fail "apt-get remove: $(tail -5 "$tmp/remove.log")"
installed=0
[ ! -e /usr/bin/vrl ] && [ ! -e /usr/share/vrl ] || fail "apt-get remove left /usr/bin/vrl or /usr/share/vrl"
echo "$(basename "$deb"): installed, ran a study from /usr/bin, removed"
