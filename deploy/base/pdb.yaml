# Voluntary disruptions (node drains, upgrades) keep at least one replica.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: patrol
  labels:
    app.kubernetes.io/name: patrol
    app.kubernetes.io/component: planner
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: patrol
      app.kubernetes.io/component: planner
