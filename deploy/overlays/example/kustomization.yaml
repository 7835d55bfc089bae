# An example site: its own namespace, the image from the site's registry, a bigger cache and
# volume for large buildings, Prometheus scrape annotations.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: covplan-site-a
resources:
  - namespace.yaml
  - ../../base
images:
  - name: covplan
    newName: registry.example.com/covplan/covplan-server
    newTag: "0.1.0"
configMapGenerator:
  - name: covplan-server
    behavior: merge
    literals:
      - COVPLAN_SERVER_WORKERS=4
      - COVPLAN_SERVER_CACHE_BYTES=8589934592
patches:
  - path: resources.yaml
