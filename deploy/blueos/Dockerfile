# papf-companion as a BlueOS extension. Build from the repository root:
#   docker buildx build --platform linux/arm64,linux/amd64 -f deploy/blueos/Dockerfile \
#       --build-arg VERSION=0.1.0 -t YOURNAME/blueos-papf-companion:0.1.0 .
# It reaches the autopilot through BlueOS's mavlink-router TCP server (host network,
# tcp:127.0.0.1:5777 by default; MAVLINK_URL overrides). docs/deploy.md ("BlueOS") says what
# has and has not been tested.
FROM python:3.11-slim-bookworm

WORKDIR /app
# the runtime install only (no [dev] extra: no MAVProxy, no GUI stack), pinned like the tests
COPY pyproject.toml constraints.txt README.md ./
COPY papf_companion ./papf_companion
COPY sitl_boat ./sitl_boat
RUN pip install --no-cache-dir -c constraints.txt . && papf-companion --version
COPY config ./config
COPY docs ./docs
COPY deploy/blueos/entrypoint.sh /entrypoint.sh
RUN chmod 0755 /entrypoint.sh

ENV PYTHONUNBUFFERED=1 \
    MAVLINK_URL=tcp:127.0.0.1:5777 \
    PAPF_CONFIG=/config/boat.yaml \
    PAPF_LOG_DIR=/logs

ARG VERSION=0.1.0
ARG DOCS_URL=""
LABEL version="${VERSION}"
LABEL permissions='{\
  "HostConfig": {\
    "NetworkMode": "host",\
    "Binds": [\
      "/usr/blueos/extensions/papf-companion/config:/config",\
      "/usr/blueos/extensions/papf-companion/logs:/logs",\
      "/dev:/dev"\
    ],\
    "Privileged": false,\
    "RestartPolicy": {"Name": "on-failure", "MaximumRetryCount": 0}\
  }\
}'
LABEL authors='[{"name": "papf-companion contributors", "email": ""}]'
LABEL company='{"about": "Obstacle and traffic avoidance for ArduRover boats", "name": "papf-companion", "email": ""}'
LABEL type="tool"
LABEL tags='["navigation", "autonomy", "collision-avoidance", "ais", "mavlink", "boat"]'
LABEL readme="${DOCS_URL}"
LABEL docs="${DOCS_URL}"
LABEL links='{}'
LABEL requirements="core >= 1.1"

ENTRYPOINT ["/entrypoint.sh"]
