#!/usr/bin/env bash
# ROS 1 (Noetic-era, from Debian 12's own packages) for the project's Python.
#
#   bash scripts/setup-ros.sh             # apt packages (root + apt only) + the .pth step
#   bash scripts/setup-ros.sh --pth-only  # only the .pth step
#
# Debian's rospy/rosbag/tf2_ros/*_msgs are pure Python under
# /usr/lib/python3/dist-packages. The project's interpreter (PYTHON, default
# `python3`: pyenv 3.11 or a venv) imports them when that directory is APPENDED
# to sys.path; a .pth file in the interpreter's site-packages does that (a .pth
# line is appended after site-packages, so pip-installed NumPy etc. keep winning).
# Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"
DIST=/usr/lib/python3/dist-packages
ROS_PKGS=(
    ros-core python3-rospy python3-rosbag
    python3-std-msgs python3-sensor-msgs python3-geometry-msgs python3-visualization-msgs
    python3-tf2-ros ros-robot-state-publisher rviz xvfb imagemagick libgl1-mesa-dri
)

if [ "${1:-}" != "--pth-only" ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    missing=()
    for p in "${ROS_PKGS[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    if [ "${#missing[@]}" -gt 0 ]; then
        echo "installing Debian packages: ${missing[*]}" >&2
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    fi
fi

# The .pth goes where the active interpreter looks: a venv's own site-packages
# when one is active, else the interpreter's (site.getsitepackages()[0]).
SITE="$("$PY" -c 'import site, sys; print(site.getsitepackages()[0])')"
PTH="$SITE/ballcatch-debian-ros.pth"
if [ -d "$DIST/rospy" ]; then
    if [ ! -f "$PTH" ] || [ "$(cat "$PTH")" != "$DIST" ]; then
        if ! printf '%s\n' "$DIST" > "$PTH" 2>/dev/null; then
            echo "setup-ros: cannot write $PTH (not writable); ROS tests will fail to import rospy" >&2
            exit 0
        fi
    fi
else
    echo "setup-ros: $DIST/rospy not found (ROS packages not installed); skipping the .pth" >&2
fi
