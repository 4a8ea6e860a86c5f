# Ingress only to the two service ports; no egress at all: the service calls
# nothing (no database, no DNS look-ups). Overlays narrow `from:` to the
# clients' namespaces (see ../overlays/example).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: patrol
  labels:
    app.kubernetes.io/name: patrol
    app.kubernetes.io/component: planner
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: patrol
      app.kubernetes.io/component: planner
  policyTypes:
    - Ingress
    - Egress
  ingress:
    - ports:
        - port: 8080
          protocol: TCP
        - port: 50051
          protocol: TCP
  egress: []
