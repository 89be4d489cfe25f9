# Options of `mmplan serve`; each key is an environment variable the binary reads (see
# `mmplan serve --help` and docs/service.md). DATABASE_URL comes from the Secret.
apiVersion: v1
kind: ConfigMap
metadata:
  name: mmplan-config
  labels:
    app.kubernetes.io/name: mmplan
    app.kubernetes.io/component: planner
data:
  MMPLAN_LISTEN: "0.0.0.0:8080"
  MMPLAN_WORKER_THREADS: "2"
  MMPLAN_CONCURRENT_JOBS: "2"
  MMPLAN_QUEUE_CAPACITY: "1000"
  MMPLAN_MAX_BODY_BYTES: "1048576"
  MMPLAN_JOB_TIME_BUDGET: "300"
  MMPLAN_MAX_TASKS: "50"
  # Set explicitly: it decides how long a dead replica's jobs wait. Heartbeats renew the lease
  # every min(lease/3, 1 s); every replica's reaper re-queues expired leases every lease
  # seconds, so a killed replica's running job is queued again 30–60 s after its last
  # heartbeat. Keep the nodes' clocks NTP-synced: skew must stay well below this.
  MMPLAN_LEASE_SECONDS: "30"
  # A job claimed this often without finishing (crashes, drains) fails instead of re-queueing.
  MMPLAN_MAX_ATTEMPTS: "3"
  # With the 5 s preStop sleep before it, must stay below terminationGracePeriodSeconds (45)
  # with a margin for the exit itself; then the running jobs are re-queued at once for the
  # other replicas.
  MMPLAN_DRAIN_SECONDS: "15"
  # PostgreSQL pool per replica: MMPLAN_DB_READERS + 2 connections (6; 3 replicas use 18).
  MMPLAN_DB_READERS: "4"
  MMPLAN_LOG_FORMAT: "json"
