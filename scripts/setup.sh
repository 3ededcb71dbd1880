#!/usr/bin/env bash
# Fresh-machine set-up for camrl: libtorch (PyPI torch==2.15.0, the version tch 0.27 needs)
# in a project-local virtual environment, the Python test peers (Cyclone DDS, rosbags),
# and the few Debian packages the build needs. Idempotent: a second run takes a second.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

TORCH_VERSION=2.15.0
VENV=.venv
stamp="$VENV/.camrl-setup-$TORCH_VERSION-v3"

if [ -f "$stamp" ] && [ -e "$VENV/torch/lib/libtorch_cpu.so" ]; then
  exit 0
fi

# Debian packages: fontconfig/freetype for plot text, iproute2 for the loopback-only
# network namespace of the test command.
need=()
for p in pkg-config libfontconfig1-dev libfreetype-dev iproute2 util-linux; do
  dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${need[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "setup: creating $VENV"
  python3 -m venv "$VENV"
fi
if ! "$VENV/bin/python" -c "import torch, sys; sys.exit(0 if torch.__version__.split('+')[0] == '$TORCH_VERSION' else 1)" 2>/dev/null; then
  echo "setup: installing torch==$TORCH_VERSION (libtorch for tch; about 5 GB, a few minutes)"
  "$VENV/bin/pip" install -q --disable-pip-version-check "torch==$TORCH_VERSION"
fi
echo "setup: installing the Python test peers (cyclonedds, rosbags, numpy) and colcon (ament_cargo)"
"$VENV/bin/pip" install -q --disable-pip-version-check -r scripts/requirements-test.txt

site=$("$VENV/bin/python" -c "import torch, os; print(os.path.dirname(torch.__file__))")
ln -sfn "$site" "$VENV/torch"
touch "$stamp"
echo "setup: done (libtorch at $VENV/torch)"
