# The service calls no Kubernetes API: its own account, with no token mounted.
apiVersion: v1
kind: ServiceAccount
metadata:
  name: patrol
  labels:
    app.kubernetes.io/name: patrol
automountServiceAccountToken: false
