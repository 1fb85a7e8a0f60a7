#!/usr/bin/env bash
# Build the Debian package (portable: no -march=native, prefix /usr) in
# ./build-deb, and with --test install it with apt, run a sample from the
# installed tree, check `import cellflow` in /usr/bin/python3 without
# PYTHONPATH, and remove the package again.
set -euo pipefail
cd "$(dirname "$0")/.."
bash maintainer/setup.sh > /dev/null # the Debian packages the build needs
start=$(date +%s)
cmake -S . -B build-deb -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr \
  -DCELLFLOW_NATIVE=OFF -DCELLFLOW_TESTS=OFF -DPython_EXECUTABLE=/usr/bin/python3 > build-deb.log 2>&1 \
  || { cat build-deb.log; exit 1; }
cmake --build build-deb -j "$(nproc)" >> build-deb.log 2>&1 || { tail -50 build-deb.log; exit 1; }
cmake --build build-deb --target doc >> build-deb.log 2>&1 || { tail -50 build-deb.log; exit 1; } # the HTML guide goes in the package
(cd build-deb && cpack -G DEB >> ../build-deb.log 2>&1) || { tail -50 build-deb.log; exit 1; }
deb=$(ls build-deb/cellflow_*.deb)
echo "Built $deb in $(( $(date +%s) - start )) s"
dpkg-deb -f "$deb" Package Version Depends

[ "${1:-}" = "--test" ] || exit 0
if dpkg-query -W -f='${Status}' cellflow 2>/dev/null | grep -q "install ok installed"; then
  echo "cellflow is already installed on this machine: not testing over it" >&2
  exit 1
fi
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
work=$(mktemp -d)
trap '$SUDO apt-get purge -y -qq cellflow > /dev/null 2>&1 || true; rm -rf "$work"' EXIT
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "./$deb" > /dev/null
cd "$work" # away from the source and build trees
env -u PYTHONPATH /usr/bin/python3 -c \
  "import cellflow, sys; assert cellflow.__file__.startswith('/usr/lib/python3/dist-packages/'), cellflow.__file__; print('import cellflow:', cellflow.__file__)"
env -u PYTHONPATH /usr/bin/cellflow /usr/share/cellflow/samples/shear_flow.py --steps 300 --no-plot \
  --out "$work/out"
test -s "$work/out/profile.dat"
echo "Debian package: installed, ran shear_flow.py from /usr/share/cellflow/samples, removed: OK"
