# An example environment: its own namespace, three replicas, a pinned image,
# the Secret generated from files that only the operator's machine holds
# (create them first: ../../README.md, "Secrets"), and a NetworkPolicy that
# admits only labelled client namespaces.
#
#   kubectl apply -k deploy/overlays/example
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: patrol-example
resources:
  - namespace.yaml
  - ../../base
images:
  - name: registry.example.com/patrol/patrol
    newTag: 0.1.0
replicas:
  - name: patrol
    count: 3
# The generated name carries a hash of the contents (patrol-secrets-<hash>)
# and kustomize rewrites the Deployment's references to it, so a new key
# rolls the pods.
secretGenerator:
  - name: patrol-secrets
    type: Opaque
    options:
      labels:
        app.kubernetes.io/name: patrol
    # cursor-keys=ID:BASE64KEY[,ID:BASE64KEY...]
    envs:
      - secrets/cursor-keys.env
    # one API key per line
    files:
      - api-keys=secrets/api-keys
patches:
  - path: patch-deployment.yaml
  - path: patch-hpa.yaml
  - path: patch-networkpolicy.yaml
