# PostgreSQL for the job store: one pod with its own volume. Replace the password (or create
# the Secret yourself and delete this one).
apiVersion: v1
kind: Secret
metadata:
  name: covplan-postgres
  labels:
    app.kubernetes.io/name: covplan
    app.kubernetes.io/component: store
type: Opaque
stringData:
  password: change-me
---
apiVersion: v1
kind: Service
metadata:
  name: covplan-postgres
  labels:
    app.kubernetes.io/name: covplan
    app.kubernetes.io/component: store
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: covplan
    app.kubernetes.io/component: store
  ports:
    - name: postgres
      port: 5432
      targetPort: postgres
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: covplan-postgres
  labels:
    app.kubernetes.io/name: covplan
    app.kubernetes.io/component: store
spec:
  serviceName: covplan-postgres
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: covplan
      app.kubernetes.io/component: store
  template:
    metadata:
      labels:
        app.kubernetes.io/name: covplan
        app.kubernetes.io/component: store
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 999
        runAsGroup: 999
        fsGroup: 999
      containers:
        - name: postgres
          image: postgres:15
          env:
            - name: POSTGRES_USER
              value: covplan
            - name: POSTGRES_DB
              value: covplan
            - name: POSTGRES_PASSWORD
              valueFrom:
                secretKeyRef:
                  name: covplan-postgres
                  key: password
            - name: PGDATA
              value: /var/lib/postgresql/data/pgdata
          ports:
            - name: postgres
              containerPort: 5432
          readinessProbe:
            exec:
              command: ["pg_isready", "-U", "covplan", "-d", "covplan"]
            periodSeconds: 5
          livenessProbe:
            exec:
              command: ["pg_isready", "-U", "covplan", "-d", "covplan"]
            periodSeconds: 10
            failureThreshold: 6
          resources:
            requests:
              cpu: 500m
              memory: 512Mi
            limits:
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: pgdata
              mountPath: /var/lib/postgresql/data
            - name: run
              mountPath: /var/run/postgresql
      volumes:
        - name: run
          emptyDir: {}
  volumeClaimTemplates:
    - metadata:
        name: pgdata
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
