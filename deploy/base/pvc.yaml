# The data directory: SQLite job store, uploads, model bundles. ReadWriteOnce: one server.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: covplan-data
  labels:
    app.kubernetes.io/name: covplan
    app.kubernetes.io/component: server
spec:
  accessModes: ["ReadWriteOnce"]
  resources:
    requests:
      storage: 20Gi
