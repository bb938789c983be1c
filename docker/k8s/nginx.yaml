# nginx in front (server/README.md "Deployment"): docker/nginx/'s image,
# routing each call by its x-placerec-map metadata to its map's index
# server; the routes are this ConfigMap (the format of
# docker/nginx/compose-routes.conf). nginx resolves the index servers'
# names when it starts: it restarts until their pods exist.
apiVersion: v1
kind: ConfigMap
metadata:
  name: placerec-nginx-routes
data:
  routes.conf: |
    upstream placerec_map_a {
      server placerec-index-a-0.placerec-index-a:50051;
      keepalive 16;
    }
    upstream placerec_map_b {
      server placerec-index-b-0.placerec-index-b:50051;
      keepalive 16;
    }
    map $placerec_map $placerec_map_upstream {
      default "";
      a placerec_map_a;
      b placerec_map_b;
    }
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: placerec-nginx
  labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: proxy}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: proxy}
  template:
    metadata:
      labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: proxy}
    spec:
      containers:
        - name: nginx
          image: placerec-nginx:latest
          ports:
            - {name: grpc, containerPort: 50050}
          volumeMounts:
            - {name: routes, mountPath: /etc/placerec/routes.conf, subPath: routes.conf, readOnly: true}
          readinessProbe:
            tcpSocket: {port: 50050}
            periodSeconds: 5
      volumes:
        - name: routes
          configMap: {name: placerec-nginx-routes}
---
apiVersion: v1
kind: Service
metadata:
  name: placerec
  labels: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: proxy}
spec:
  selector: {app.kubernetes.io/name: placerec, app.kubernetes.io/component: proxy}
  ports:
    - {name: grpc, port: 50050, targetPort: grpc}
