# patrol: the stateless chaotic patrol planner. A base for overlays: it names
# no namespace-specific secret values. Its Deployment reads the Secret
# `patrol-secrets` (keys `cursor-keys` and `api-keys`), which every overlay
# provides (see ../overlays/example and ../README.md).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: patrol
labels:
  - pairs:
      app.kubernetes.io/part-of: patrol
      app.kubernetes.io/managed-by: kustomize
    includeSelectors: false
resources:
  - serviceaccount.yaml
  - deployment.yaml
  - service.yaml
  - service-grpc-headless.yaml
  - hpa.yaml
  - pdb.yaml
  - networkpolicy.yaml
images:
  - name: patrol
    newName: registry.example.com/patrol/patrol
    newTag: 0.1.0
