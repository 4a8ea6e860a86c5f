# Headless: DNS returns every ready pod, for gRPC clients that balance
# themselves (`dns:///patrol-grpc.<namespace>.svc:50051`, round_robin).
apiVersion: v1
kind: Service
metadata:
  name: patrol-grpc
  labels:
    app.kubernetes.io/name: patrol
    app.kubernetes.io/component: planner
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: patrol
    app.kubernetes.io/component: planner
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
