# One virtual IP for both transports. kube-proxy balances connections, not
# requests: a gRPC client holds one HTTP/2 connection, so for long-lived robot
# streams spread across replicas use patrol-grpc (headless) with client-side
# round-robin, or a mesh / gateway that balances HTTP/2 requests.
apiVersion: v1
kind: Service
metadata:
  name: patrol
  labels:
    app.kubernetes.io/name: patrol
    app.kubernetes.io/component: planner
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: patrol
    app.kubernetes.io/component: planner
  ports:
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
      appProtocol: http
    # Plain-text HTTP/2 (gRPC). With PATROL_TLS_CERT set, change it to
    # `https` (or your gateway's gRPC-over-TLS value).
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
