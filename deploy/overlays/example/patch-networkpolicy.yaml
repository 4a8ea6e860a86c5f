# Only namespaces labelled patrol.example.com/client=true (the fleet manager,
# the robot gateways, the Prometheus that scrapes /metrics) reach the pods:
#   kubectl label namespace fleet patrol.example.com/client=true
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: patrol
spec:
  ingress:
    - from:
        - namespaceSelector:
            matchLabels:
              patrol.example.com/client: "true"
      ports:
        - port: 8080
          protocol: TCP
        - port: 50051
          protocol: TCP
