# Several replicas sharing one PostgreSQL database and its job queue: `kubectl apply -k
# deploy/kubernetes/multi-replica-postgres`. The PostgreSQL server is not part of these
# manifests; it needs an existing database, a role that owns it (the migrations create the
# tables at start-up, under an advisory lock, so replicas may start together) and
# max_connections above replicas × (MMPLAN_DB_READERS + 2), plus one pod's worth while a
# rolling update surges (docs/deploy.md, "PostgreSQL").
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - configmap.yaml
  - secret.yaml
  - deployment.yaml
  - service.yaml
  - poddisruptionbudget.yaml
images:
  # Point this at your registry: newName: <registry>/mmplan, newTag: <version>.
  - name: mmplan
    newTag: "0.1.0"
