apiVersion: apps/v1
kind: Deployment
metadata:
  name: mmplan
  labels:
    app.kubernetes.io/name: mmplan
    app.kubernetes.io/component: planner
spec:
  # Replicas share the job queue in PostgreSQL (claims with SKIP LOCKED under a lease).
  replicas: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 1
      maxSurge: 1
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
      # SIGTERM: /readyz fails, running jobs get MMPLAN_DRAIN_SECONDS (15 s) and are re-queued
      # for another replica; the process exits well within 25 s. 45 s leaves room before SIGKILL.
      terminationGracePeriodSeconds: 45
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: mmplan
              app.kubernetes.io/component: planner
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
          env:
            - name: DATABASE_URL
              valueFrom:
                secretKeyRef:
                  name: mmplan-secrets
                  key: DATABASE_URL
            - name: MMPLAN_TOKENS
              valueFrom:
                secretKeyRef:
                  name: mmplan-secrets
                  key: MMPLAN_TOKENS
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
          # /livez does not touch the database: a PostgreSQL outage makes every replica unready
          # (/readyz queries the database) without restarting them.
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          startupProbe:
            # Connecting to PostgreSQL and the migrations (one replica migrates, the others wait
            # for its advisory lock) happen before the port opens: up to 60 s here.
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
            # No persistent volume: the state is in PostgreSQL. /tmp is scratch only.
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: tmp
          emptyDir:
            sizeLimit: 256Mi
