# Several covplan-server replicas sharing one PostgreSQL job store and one data volume
# (docs/deploy.md, "Scaling out"): any replica accepts a request, queued jobs are claimed by
# whichever replica has a free worker, a replica that dies has its jobs taken over by the others
# once its leases run out, and a robot that reconnects to another replica resumes its session.
#   kubectl apply -k deploy/overlays/replicated
# PostgreSQL here is a one-pod StatefulSet; to use a database you run already, drop
# postgres.yaml from the resources and set COVPLAN_SERVER_STORE (and the Secret's PGPASSWORD)
# to it.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: covplan-replicated
resources:
  - namespace.yaml
  - ../../base
  - postgres.yaml
configMapGenerator:
  - name: covplan-server
    behavior: merge
    literals:
      # libpq's URI; the password comes from the Secret as PGPASSWORD (server.yaml).
      - COVPLAN_SERVER_STORE=postgresql://covplan@covplan-postgres:5432/covplan?connect_timeout=10
      # A replica that stops renewing (it died) has its jobs taken over after this.
      - COVPLAN_SERVER_JOB_LEASE_SECONDS=15
patches:
  - path: server.yaml
  - path: shared-volume.yaml
