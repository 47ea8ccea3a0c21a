#!/usr/bin/env bash
# Makes a real ROS 2 Jazzy usable for this project and runs a command inside it.
#
#   scripts/ros2_jazzy.sh [--quiet] COMMAND [ARGS...]   (./nh ros2 COMMAND ... calls this)
#
# Which Jazzy, first match wins:
#   1. one already sourced in this shell (ROS_DISTRO=jazzy and `ros2` on PATH): a ROS machine;
#   2. /opt/ros/jazzy (Debian/Ubuntu packages of ROS 2 Jazzy);
#   3. /opt/nh-ros2-jazzy, installed if needed from the shared minimal build
#      (NH_ROS2_SHARED, default ../shared/ros2-jazzy beside the repository; its
#      install.sh unpacks it and installs the Debian runtime libraries it names).
# None found: exit 3 with one line saying why (the interop tests skip on it).
#
# Then the colcon workspace ros2_ws/ is built against it (colcon build
# --symlink-install, exactly as the README tells users; rebuilt only when a package
# manifest, setup.py or interface file changed) and sourced, and COMMAND runs.
# `scripts/ros2_jazzy.sh env` prints the resulting environment (NUL-separated) for tests.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="$ROOT/ros2_ws"
SHARED="${NH_ROS2_SHARED:-$ROOT/../shared/ros2-jazzy}"
quiet=0
if [ "${1:-}" = "--quiet" ]; then quiet=1; shift; fi
say() { [ "$quiet" = 1 ] || echo "[ros2] $*" >&2; }

source_jazzy() {
  if [ "${ROS_DISTRO:-}" = "jazzy" ] && command -v ros2 >/dev/null 2>&1; then
    say "using the sourced ROS 2 Jazzy ($(command -v ros2))"; return 0
  fi
  if [ -f /opt/ros/jazzy/setup.bash ]; then
    say "using /opt/ros/jazzy"
    set +u; source /opt/ros/jazzy/setup.bash; set -u; return 0
  fi
  if [ ! -f /opt/nh-ros2-jazzy/setup.bash ] || [ -f "$SHARED/install.sh" ]; then
    if [ ! -f "$SHARED/install.sh" ]; then
      echo "[ros2] no ROS 2 Jazzy: none sourced, no /opt/ros/jazzy, no /opt/nh-ros2-jazzy and no shared build at $SHARED" >&2
      exit 3
    fi
    # install.sh is idempotent (a stamp of the archives); it needs root for apt-get.
    if ! bash "$SHARED/install.sh" >/tmp/nh-ros2-install.log 2>&1; then
      echo "[ros2] installing the shared ROS 2 Jazzy failed (log: /tmp/nh-ros2-install.log):" >&2
      tail -5 /tmp/nh-ros2-install.log >&2; exit 3
    fi
  fi
  say "using /opt/nh-ros2-jazzy (the shared minimal Jazzy)"
  set +u; source /opt/nh-ros2-jazzy/setup.bash; set -u
}

build_workspace() {
  # The build's inputs that are not symlinked by --symlink-install.
  local stamp
  stamp=$(cd "$ROOT/src" && find . \( -name package.xml -o -name setup.py -o -name setup.cfg \
            -o -name CMakeLists.txt -o -name '*.msg' -o -name '*.srv' \) -print0 | sort -z \
          | xargs -0 sha256sum | sha256sum | cut -c1-16)
  stamp="$stamp-$(command -v ros2)"
  if [ "$(cat "$WS/install/.nh-build-stamp" 2>/dev/null)" != "$stamp" ]; then
    say "colcon build --symlink-install in $WS (clean: the package metadata changed)"
    # colcon never removes what a package stopped installing (a moved console script
    # would stay listed by `ros2 pkg executables`), so a changed stamp rebuilds clean.
    rm -rf "$WS/build" "$WS/install"
    if ! (cd "$WS" && colcon build --symlink-install --base-paths src \
            --event-handlers console_cohesion- >"$WS/colcon-build.log" 2>&1); then
      echo "[ros2] colcon build failed (log: $WS/colcon-build.log):" >&2
      tail -20 "$WS/colcon-build.log" >&2; exit 4
    fi
    echo "$stamp" > "$WS/install/.nh-build-stamp"
  fi
  set +u; source "$WS/install/local_setup.bash"; set -u
}

[ $# -gt 0 ] || { sed -n '2,17p' "$0"; exit 2; }
source_jazzy
build_workspace
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_cyclonedds_cpp}"
if [ "$1" = "env" ]; then exec env -0; fi
exec "$@"
