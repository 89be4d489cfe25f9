# Cluster-internal; API requests need a bearer token (MMPLAN_TOKENS in secret.yaml), the probe
# and metrics paths do not.
apiVersion: v1
kind: Service
metadata:
  name: mmplan
  labels:
    app.kubernetes.io/name: mmplan
    app.kubernetes.io/component: planner
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: mmplan
    app.kubernetes.io/component: planner
  ports:
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
