apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: patrol
spec:
  # Equal to the overlay's replica count.
  minReplicas: 3
  maxReplicas: 12
