# Replace both placeholders before applying; never commit real credentials.
#
# DATABASE_URL: the shared PostgreSQL database; the role must own it (or may create tables in
# its schema public): migrations run at start-up. Use sslmode=verify-full (with
# sslrootcert=… for a private CA) across untrusted networks; require encrypts without checking
# the certificate.
#
# MMPLAN_TOKENS: access tokens as `name:role:sha256hex` entries (docs/access-control.md);
# the placeholder's digest (all zeros) matches no token.
apiVersion: v1
kind: Secret
metadata:
  name: mmplan-secrets
  labels:
    app.kubernetes.io/name: mmplan
    app.kubernetes.io/component: planner
type: Opaque
stringData:
  DATABASE_URL: "postgres://mmplan:REPLACE-ME@postgres:5432/mmplan?sslmode=require"
  MMPLAN_TOKENS: "replace-me:admin:0000000000000000000000000000000000000000000000000000000000000000"
