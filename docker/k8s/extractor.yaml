# The stateless extraction tier (server/README.md "Deployment"): extractors
# behind a headless Service, so the index servers' dns:/// target resolves
# to every ready pod and gRPC's round_robin spreads the frames over them;
# a HorizontalPodAutoscaler adds pods when their CPU is busy. Probes ask
# grpc.health.v1 (Kubernetes' own gRPC probe).
#
#   kubectl apply -f docker/k8s/
apiVersion: apps/v1
kind: Deployment
metadata:
  name: placerec-extractor
  labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: extractor}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: extractor}
  template:
    metadata:
      labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: extractor}
    spec:
      terminationGracePeriodSeconds: 30
      containers:
        - name: extractor
          image: placerec:latest
          args:
            - --role=extractor
            - --listen=0.0.0.0:50052
            - --metrics-listen=0.0.0.0:9464
            - --insecure
            - --workers=2
            # Each index server's connection ends within a minute, so it
            # resolves the Service again and finds pods the autoscaler added.
            - --max-connection-age=60
          ports:
            - {name: grpc, containerPort: 50052}
            - {name: metrics, containerPort: 9464}
          resources:
            # One frame's pipeline is about one core (README "pipeline cost");
            # the autoscaler's utilisation is of this request.
            requests: {cpu: "2", memory: 1Gi}
            limits: {memory: 2Gi}
          readinessProbe:
            grpc: {port: 50052}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50052}
            periodSeconds: 10
            failureThreshold: 3
---
apiVersion: v1
kind: Service
metadata:
  name: placerec-extractor
  labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: extractor}
spec:
  clusterIP: None  # headless: DNS answers every ready pod, for gRPC's client-side round_robin
  selector: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: extractor}
  ports:
    - {name: grpc, port: 50052, targetPort: grpc}
---
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: placerec-extractor
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: placerec-extractor
  minReplicas: 2
  maxReplicas: 16
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: {type: Utilization, averageUtilization: 70}
