# Voluntary disruptions (node drains) wait for the operator: the one replica holds running jobs
# and robot sessions. Drain by scaling to 0 when no job runs (docs/deploy.md).
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: covplan-server
  labels:
    app.kubernetes.io/name: covplan
    app.kubernetes.io/component: server
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: covplan
      app.kubernetes.io/component: server
