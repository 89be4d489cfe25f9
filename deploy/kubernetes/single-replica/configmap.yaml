# Options of `mmplan serve`; each key is an environment variable the binary reads (see
# `mmplan serve --help` and docs/service.md).
apiVersion: v1
kind: ConfigMap
metadata:
  name: mmplan-config
  labels:
    app.kubernetes.io/name: mmplan
    app.kubernetes.io/component: planner
data:
  MMPLAN_LISTEN: "0.0.0.0:8080"
  # On the persistent volume mounted at /var/lib/mmplan.
  DATABASE_URL: "sqlite:///var/lib/mmplan/mmplan.db"
  # Matches the CPU limit of the container (2).
  MMPLAN_WORKER_THREADS: "2"
  MMPLAN_CONCURRENT_JOBS: "2"
  MMPLAN_QUEUE_CAPACITY: "1000"
  MMPLAN_MAX_BODY_BYTES: "1048576"
  MMPLAN_JOB_TIME_BUDGET: "300"
  MMPLAN_MAX_TASKS: "50"
  MMPLAN_LEASE_SECONDS: "30"
  MMPLAN_MAX_ATTEMPTS: "3"
  # With the 5 s preStop sleep before it, must stay below terminationGracePeriodSeconds (45)
  # with a margin for the exit itself.
  MMPLAN_DRAIN_SECONDS: "15"
  MMPLAN_DB_READERS: "4"
  MMPLAN_LOG_FORMAT: "json"
