apiVersion: apps/v1
kind: Deployment
metadata:
  name: mmplan
  labels:
    app.kubernetes.io/name: mmplan
    app.kubernetes.io/component: planner
spec:
  # SQLite: exactly one writer. Never scale this Deployment; use multi-replica-postgres.
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/name: mmplan
      app.kubernetes.io/component: planner
  template:
    metadata:
      labels:
        app.kubernetes.io/name: mmplan
        app.kubernetes.io/component: planner
    spec:
      # SIGTERM: /readyz fails, running jobs get MMPLAN_DRAIN_SECONDS (15 s) and are re-queued;
      # the process exits well within 25 s. 45 s leaves room before the SIGKILL.
      terminationGracePeriodSeconds: 45
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        # The volume is made group-writable for gid 10001.
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: mmplan
          image: mmplan:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["serve"]
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          envFrom:
            - configMapRef:
                name: mmplan-config
            - secretRef:
                name: mmplan-secrets
          # Before SIGTERM: keep serving while the endpoints controller and load balancers take
          # the pod out of rotation (they learn of its deletion at the same time as the kubelet),
          # so no request meets a closed port. Counts against terminationGracePeriodSeconds.
          lifecycle:
            preStop:
              exec:
                command: ["sleep", "5"]
          livenessProbe:
            httpGet:
              path: /livez
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          startupProbe:
            # Migrations run before the port opens.
            httpGet:
              path: /livez
              port: http
            periodSeconds: 2
            failureThreshold: 30
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            # The only writable paths: the database and SQLite's temporary files.
            - name: data
              mountPath: /var/lib/mmplan
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: mmplan-data
        - name: tmp
          emptyDir:
            sizeLimit: 256Mi
