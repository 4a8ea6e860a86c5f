# The pods meet the "restricted" Pod Security Standard: enforce it.
apiVersion: v1
kind: Namespace
metadata:
  name: patrol-example
  labels:
    pod-security.kubernetes.io/enforce: restricted
    pod-security.kubernetes.io/enforce-version: latest
    pod-security.kubernetes.io/warn: restricted
    pod-security.kubernetes.io/audit: restricted
