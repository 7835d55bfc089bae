# One replica: the SQLite job store and the bundle cache belong to one process, so a second
# replica on the same volume would corrupt nothing only by luck. Recreate, not RollingUpdate:
# the old pod releases the volume before the new one opens it.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: covplan-server
  labels:
    app.kubernetes.io/name: covplan
    app.kubernetes.io/component: server
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: covplan
      app.kubernetes.io/component: server
  strategy:
    type: Recreate
  template:
    metadata:
      labels:
        app.kubernetes.io/name: covplan
        app.kubernetes.io/component: server
    spec:
      # SIGTERM: health goes NOT_SERVING, running jobs are cancelled (FAILED with a reason),
      # the server drains for 5 s.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: covplan-server
          image: covplan:dev
          imagePullPolicy: IfNotPresent
          envFrom:
            - configMapRef:
                name: covplan-server
          ports:
            - name: grpc
              containerPort: 50051
            - name: metrics
              containerPort: 9090
          # Native gRPC probes (grpc.health.v1.Health, Kubernetes >= 1.24).
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 2
            failureThreshold: 30
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 5
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            failureThreshold: 6
          resources:
            # A planning job on a 1,500 m² floor peaks near 1 GiB; the cache holds up to
            # COVPLAN_CACHE_BYTES of bundles (docs/deploy.md, sizing).
            requests:
              cpu: "2"
              memory: 4Gi
            limits:
              memory: 8Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /data
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: covplan-data
        - name: tmp
          emptyDir: {}
