#!/usr/bin/env bash
# Install papf-companion as a systemd service on a companion computer (Debian 12 or Raspberry
# Pi OS Bookworm, Python 3.11): a system user, /etc/papf-companion/ with a starting config,
# the log directory, a venv with the lean runtime install (no ground-station stack) and the
# systemd unit. Run it as root from a checkout: `sudo deploy/install.sh [--enable]`.
# docs/deploy.md ("Install as a service") explains each step.
set -euo pipefail

SRC="$(cd "$(dirname "$0")/.." && pwd)"
PREFIX=/opt/papf-companion
VENV=""
CONFIG_DIR=/etc/papf-companion
LOG_DIR=/var/log/papf-companion
STATE_DIR=/var/lib/papf-companion
SERVICE_USER=papf
PYTHON=python3
ROOT=""
MAKE_VENV=1
ENABLE=0

usage() {
    cat <<EOF
usage: $0 [--enable] [--prefix DIR] [--venv DIR] [--config-dir DIR] [--log-dir DIR]
          [--user NAME] [--python PYTHON] [--root DIR] [--no-venv]
  --enable      also enable and start the service (systemctl enable --now)
  --prefix      where the venv and docs go (default $PREFIX)
  --venv        the venv (default PREFIX/venv)
  --config-dir  default $CONFIG_DIR (boat.yaml is created there if missing)
  --log-dir     default $LOG_DIR
  --user        the service's user (default $SERVICE_USER; created as a system user)
  --python      the interpreter for the venv (3.11 or newer; default python3)
  --root DIR    stage everything under DIR (an image being built): no user is created,
                nothing is chown'ed and systemctl is not called
  --no-venv     skip creating the venv (it exists already, or --venv names another)
EOF
}

fail() { echo "install.sh: error: $*" >&2; exit 2; }

while [ $# -gt 0 ]; do
    case "$1" in
        --enable) ENABLE=1 ;;
        --prefix) PREFIX="${2:?--prefix needs a directory}"; shift ;;
        --venv) VENV="${2:?--venv needs a directory}"; shift ;;
        --config-dir) CONFIG_DIR="${2:?--config-dir needs a directory}"; shift ;;
        --log-dir) LOG_DIR="${2:?--log-dir needs a directory}"; shift ;;
        --user) SERVICE_USER="${2:?--user needs a name}"; shift ;;
        --python) PYTHON="${2:?--python needs an interpreter}"; shift ;;
        --root) ROOT="${2:?--root needs a directory}"; shift ;;
        --no-venv) MAKE_VENV=0 ;;
        -h|--help) usage; exit 0 ;;
        *) usage >&2; fail "unknown option '$1'" ;;
    esac
    shift
done
VENV="${VENV:-$PREFIX/venv}"

if [ -z "$ROOT" ] && [ "$(id -u)" -ne 0 ]; then
    fail "run as root (sudo $0), or stage with --root DIR"
fi
if [ "$MAKE_VENV" -eq 1 ]; then
    "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
        || fail "$PYTHON is older than 3.11; install python3.11 or pass --python"
fi

echo "== user $SERVICE_USER"
if [ -z "$ROOT" ]; then
    if ! id -u "$SERVICE_USER" >/dev/null 2>&1; then
        useradd --system --home-dir "$STATE_DIR" --no-create-home \
            --shell /usr/sbin/nologin "$SERVICE_USER"
    fi
    # serial ports (the autopilot's telemetry port, an AIS receiver) belong to dialout
    getent group dialout >/dev/null && usermod -a -G dialout "$SERVICE_USER"
else
    echo "   (staged under $ROOT: create it on the target with useradd --system)"
fi

echo "== directories"
install -d -m 0755 "$ROOT$CONFIG_DIR" "$ROOT$PREFIX"
install -d -m 0750 "$ROOT$LOG_DIR" "$ROOT$STATE_DIR"
if [ -z "$ROOT" ]; then
    chown "$SERVICE_USER:$SERVICE_USER" "$ROOT$LOG_DIR" "$ROOT$STATE_DIR"
fi

echo "== config $CONFIG_DIR/boat.yaml"
if [ ! -e "$ROOT$CONFIG_DIR/boat.yaml" ]; then
    install -m 0644 "$SRC/config/service.yaml" "$ROOT$CONFIG_DIR/boat.yaml"
    # the shipped config's chart.file is relative to the config's folder
    cp -r "$SRC/config/sim" "$ROOT$CONFIG_DIR/sim"
    echo "   created from config/service.yaml: edit connection.url, goals and chart"
else
    echo "   kept the existing file"
fi

echo "== venv $VENV"
if [ "$MAKE_VENV" -eq 1 ]; then
    "$PYTHON" -m venv "$ROOT$VENV"
    "$ROOT$VENV/bin/pip" install --quiet --upgrade pip
    # the runtime only: no [dev] extra, so no MAVProxy and no GUI stack
    "$ROOT$VENV/bin/pip" install --quiet -c "$SRC/constraints.txt" "$SRC"
    "$ROOT$VENV/bin/papf-companion" --version
else
    echo "   skipped (--no-venv)"
fi
cp -r "$SRC/docs" "$ROOT$PREFIX/docs"

echo "== systemd unit"
UNIT="$ROOT/etc/systemd/system/papf-companion.service"
install -d -m 0755 "$(dirname "$UNIT")"
sed -e "s#/opt/papf-companion/venv#$VENV#g" \
    -e "s#/opt/papf-companion#$PREFIX#g" \
    -e "s#/etc/papf-companion#$CONFIG_DIR#g" \
    -e "s#/var/log/papf-companion#$LOG_DIR#g" \
    -e "s#^User=papf#User=$SERVICE_USER#" -e "s#^Group=papf#Group=$SERVICE_USER#" \
    "$SRC/deploy/systemd/papf-companion.service" > "$UNIT"
chmod 0644 "$UNIT"
echo "   $UNIT"
if [ -z "$ROOT" ] && command -v systemctl >/dev/null; then
    systemctl daemon-reload
    if [ "$ENABLE" -eq 1 ]; then
        systemctl enable --now papf-companion.service
    fi
fi

cat <<EOF
== next
  $VENV/bin/papf-companion check-config $CONFIG_DIR/boat.yaml
  $VENV/bin/papf-companion preflight --config $CONFIG_DIR/boat.yaml
  sudo systemctl enable --now papf-companion    # then: journalctl -u papf-companion -f
EOF
