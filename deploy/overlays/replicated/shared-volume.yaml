# One data volume for all replicas (uploads, model bundles, conversion work folders): it must be
# ReadWriteMany, on a file system with atomic rename within a directory and close-to-open
# consistency (NFS v4, CephFS; docs/deploy.md). Set the storage class of such a file system.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: covplan-data
spec:
  accessModes: ["ReadWriteMany"]
  storageClassName: shared-files
