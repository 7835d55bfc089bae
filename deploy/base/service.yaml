apiVersion: v1
kind: Service
metadata:
  name: covplan-server
  labels:
    app.kubernetes.io/name: covplan
    app.kubernetes.io/component: server
spec:
  selector:
    app.kubernetes.io/name: covplan
    app.kubernetes.io/component: server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      appProtocol: grpc
    - name: metrics
      port: 9090
      targetPort: metrics
