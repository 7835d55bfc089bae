# The server as replicas: two or more, replaced one at a time (each gives its running jobs back
# to the queue when it stops), ready only while the job store answers.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: covplan-server
spec:
  replicas: 2
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    spec:
      # Replicas on different nodes where there are several.
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: covplan
              app.kubernetes.io/component: server
      containers:
        - name: covplan-server
          env:
            # The pod's name: the replica's id in the store, in logs and in metrics.
            - name: COVPLAN_SERVER_REPLICA_ID
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: PGPASSWORD
              valueFrom:
                secretKeyRef:
                  name: covplan-postgres
                  key: password
          # Out of the Service while the job store does not answer; alive all the same (the
          # liveness probe asks the overall status, which does not depend on the store).
          readinessProbe:
            grpc:
              port: 50051
              service: readiness
            periodSeconds: 5
