# covplan-server's flags (covplan-server --help) as its environment: COVPLAN_SERVER_<FLAG>.
apiVersion: v1
kind: ConfigMap
metadata:
  name: covplan-server
  labels:
    app.kubernetes.io/name: covplan
    app.kubernetes.io/component: server
data:
  COVPLAN_SERVER_LISTEN: "0.0.0.0:50051"
  COVPLAN_SERVER_DATA_DIR: "/data"
  COVPLAN_SERVER_METRICS_LISTEN: "0.0.0.0:9090"
  COVPLAN_SERVER_WORKERS: "2"
  COVPLAN_SERVER_QUEUE: "64"
  # In-memory bundle cache; keep it below the memory limit minus the jobs' working memory.
  COVPLAN_SERVER_CACHE_BYTES: "2147483648"
  COVPLAN_SERVER_MAX_UPLOAD_BYTES: "536870912"
  COVPLAN_SERVER_CONVERSION_TIMEOUT: "900"
  COVPLAN_SERVER_LOG_FORMAT: "json"
