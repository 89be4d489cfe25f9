# Replace both placeholders before applying; never commit real credentials.
#
# DATABASE_URL: the shared PostgreSQL database; the role must own it (or may create tables in
# its schema public): migrations run at start-up. mmplan is built without PostgreSQL TLS:
# connections are plaintext, and sslmode=require/verify-ca/verify-full make it exit at
# start-up, so keep the database on a trusted network.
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
  DATABASE_URL: "postgres://mmplan:REPLACE-ME@postgres:5432/mmplan?sslmode=disable"
  MMPLAN_TOKENS: "replace-me:admin:0000000000000000000000000000000000000000000000000000000000000000"
