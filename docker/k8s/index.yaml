# The index servers (server/README.md "Deployment"): one StatefulSet per map,
# of one pod (a map has one writer), its database on a PersistentVolumeClaim
# of its own (volumeClaimTemplates), extraction on the placerec-extractor
# pool. A headless Service per map gives its pod a stable name for nginx's
# routes (docker/k8s/nginx.yaml). A map more: a copy of one block with its name.
apiVersion: v1
kind: Service
metadata:
  name: placerec-index-a
  labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: index, placerec/map: a}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: index, placerec/map: a}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: placerec-index-a
  labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: index, placerec/map: a}
spec:
  serviceName: placerec-index-a
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: index, placerec/map: a}
  template:
    metadata:
      labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: index, placerec/map: a}
    spec:
      terminationGracePeriodSeconds: 30
      securityContext: {fsGroup: 10001}  # the image's placerec user (uid and gid 10001) may write the volume
      containers:
        - name: index
          image: placerec:latest
          args:
            - --maps=a
            - --db=/var/lib/placerec/placerec.db
            - --listen=0.0.0.0:50051
            - --metrics-listen=0.0.0.0:9464
            - --insecure
            - --extractors=dns:///placerec-extractor:50052
            - --workers=8
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          volumeMounts:
            - {name: data, mountPath: /var/lib/placerec}
          resources:
            requests: {cpu: "1", memory: 2Gi}
          # SERVING only once the index is rebuilt from the database: up to
          # 10 minutes for a large map (storage/README.md "Figures").
          startupProbe:
            grpc: {port: 50051}
            periodSeconds: 5
            failureThreshold: 120
          readinessProbe:
            grpc: {port: 50051}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 10
            failureThreshold: 3
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests: {storage: 20Gi}
---
apiVersion: v1
kind: Service
metadata:
  name: placerec-index-b
  labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: index, placerec/map: b}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: index, placerec/map: b}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: placerec-index-b
  labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: index, placerec/map: b}
spec:
  serviceName: placerec-index-b
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: index, placerec/map: b}
  template:
    metadata:
      labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: index, placerec/map: b}
    spec:
      terminationGracePeriodSeconds: 30
      securityContext: {fsGroup: 10001}
      containers:
        - name: index
          image: placerec:latest
          args:
            - --maps=b
            - --db=/var/lib/placerec/placerec.db
            - --listen=0.0.0.0:50051
            - --metrics-listen=0.0.0.0:9464
            - --insecure
            - --extractors=dns:///placerec-extractor:50052
            - --workers=8
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          volumeMounts:
            - {name: data, mountPath: /var/lib/placerec}
          resources:
            requests: {cpu: "1", memory: 2Gi}
          startupProbe:
            grpc: {port: 50051}
            periodSeconds: 5
            failureThreshold: 120
          readinessProbe:
            grpc: {port: 50051}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 10
            failureThreshold: 3
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests: {storage: 20Gi}
