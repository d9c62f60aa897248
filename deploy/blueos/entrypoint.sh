#!/bin/sh
# BlueOS extension entry point: wait for the operator's config, check it, then run the
# service against BlueOS's mavlink-router. A bad config exits 2 (see docs/deploy.md).
set -eu
while [ ! -f "$PAPF_CONFIG" ]; do
    echo "papf-companion: waiting for $PAPF_CONFIG (on the vehicle:" \
         "/usr/blueos/extensions/papf-companion/config/boat.yaml; start from" \
         "/app/config/service.yaml)"
    sleep 30
done
papf-companion check-config "$PAPF_CONFIG"
mkdir -p "$PAPF_LOG_DIR"
exec papf-companion run --config "$PAPF_CONFIG" --connect "$MAVLINK_URL" \
    --log-dir "$PAPF_LOG_DIR" --quiet
