apiVersion: apps/v1
kind: Deployment
metadata:
  name: patrol
spec:
  template:
    spec:
      containers:
        - name: patrol
          env:
            # A cursor older than this is refused; it is also how long an old
            # cursor key must stay after a rotation (README: "Rotating cursor keys").
            - name: PATROL_CURSOR_TTL_SECONDS
              value: "86400"
            - name: PATROL_CONCURRENCY_LIMIT
              value: "64"
          resources:
            requests:
              cpu: 500m
              memory: 256Mi
            limits:
              cpu: "2"
              memory: 1Gi
