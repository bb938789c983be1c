# Debian's nginx with docker/nginx/maps.conf.template, routing each call to
# the index server of its map. The routes (an upstream per map) are the
# deployment's: mounted at /etc/placerec/routes.conf (compose.yaml mounts
# compose-routes.conf; docker/k8s/nginx.yaml a ConfigMap). Build context:
# this folder.
#
#   docker build -t placerec-nginx docker/nginx
FROM debian:bookworm
RUN apt-get update \
 && apt-get install -y --no-install-recommends nginx \
 && rm -rf /var/lib/apt/lists/*
COPY maps.conf.template /etc/placerec/maps.conf.template
# nginx's workers run as nobody: they write its temporary files in the prefix.
RUN install -d -o nobody /var/lib/placerec-nginx \
 && sed -e 's|@PREFIX@|/var/lib/placerec-nginx|g' -e 's|@LISTEN@|0.0.0.0:50050|g' \
        -e 's|@ROUTES@|/etc/placerec/routes.conf|g' /etc/placerec/maps.conf.template > /etc/placerec/nginx.conf
EXPOSE 50050
CMD ["nginx", "-c", "/etc/placerec/nginx.conf", "-g", "daemon off;"]
