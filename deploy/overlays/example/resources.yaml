apiVersion: apps/v1
kind: Deployment
metadata:
  name: covplan-server
spec:
  template:
    metadata:
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      containers:
        - name: covplan-server
          resources:
            requests:
              cpu: "4"
              memory: 12Gi
            limits:
              memory: 16Gi
