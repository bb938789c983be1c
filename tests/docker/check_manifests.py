#!/usr/bin/env python3
"""Checks docker/compose.yaml and docker/k8s/*.yaml as far as a machine
without Docker or Kubernetes can (server/README.md "Deployment"):

- every --flag a placerec container passes is in `placerec-server --help`,
  every flag of a health check in `placerec health --help`;
- Kubernetes: each placerec container probes grpc.health.v1 on the port it
  listens on; the extractors' Service is headless and is what the index
  servers' --extractors names; the autoscaler scales the extractor
  Deployment on CPU; each index StatefulSet serves one map, has one pod, a
  PersistentVolumeClaim template and a headless Service;
- nginx's routes (compose-routes.conf, the ConfigMap) route every map an
  index server serves to that server, and `nginx -t` accepts them with
  docker/nginx/maps.conf.template.

  python3 tests/docker/check_manifests.py SOURCE_DIR BIN_DIR
"""
import glob
import os
import re
import shlex
import subprocess
import sys
import tempfile

import yaml

PLACEREC_IMAGE = "placerec:latest"
failures = []


def fail(where, what):
    failures.append(f"{where}: {what}")


def help_flags(*command):
    text = subprocess.run(command + ("--help",), capture_output=True, text=True, check=True).stdout
    return set(re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*)", text))


def check_flags(where, args, known):
    for arg in args:
        if arg.startswith("--") and arg.split("=", 1)[0] not in known:
            fail(where, f"{arg.split('=', 1)[0]} is not an option of the binary (--help)")


def flag_value(args, name):
    """The value of --name=VALUE or --name VALUE in args; None when absent."""
    for i, arg in enumerate(args):
        if arg.startswith(name + "="):
            return arg.split("=", 1)[1]
        if arg == name and i + 1 < len(args):
            return args[i + 1]
    return None


def port_of(address):
    return int(address.rsplit(":", 1)[1]) if address else None


def routes_of(text):
    """nginx routes: {map: (host, port)} from the upstream blocks and the map block."""
    upstreams = dict(re.findall(r"upstream\s+(\S+)\s*\{[^}]*?server\s+(\S+?);", text))
    block = re.search(r"map\s+\$placerec_map\s+\$placerec_map_upstream\s*\{([^}]*)\}", text)
    routes = {}
    for name, upstream in re.findall(r"^\s*([a-z0-9-]+)\s+(\S+);", block.group(1) if block else "", re.M):
        if name != "default":
            host, port = upstreams.get(upstream, ":0").rsplit(":", 1)
            routes[name] = (host, int(port))
    return routes


def nginx_accepts(source, where, routes_text):
    """nginx -t of the template with these routes, their hosts on loopback."""
    with tempfile.TemporaryDirectory() as prefix:
        os.chmod(prefix, 0o777)
        routes = os.path.join(prefix, "routes.conf")
        with open(routes, "w") as out:
            out.write(re.sub(r"server\s+[^:;\s]+:", "server 127.0.0.1:", routes_text))
        template = open(os.path.join(source, "docker/nginx/maps.conf.template")).read()
        config = os.path.join(prefix, "nginx.conf")
        with open(config, "w") as out:
            out.write(template.replace("@PREFIX@", prefix).replace("@LISTEN@", "127.0.0.1:1")
                      .replace("@ROUTES@", routes))
        test = subprocess.run(["/usr/sbin/nginx", "-t", "-p", prefix, "-c", config], capture_output=True, text=True)
        if test.returncode != 0:
            fail(where, "nginx -t refuses the routes: " + test.stderr.strip())


def check_compose(source, server_flags, health_flags):
    compose = yaml.safe_load(open(os.path.join(source, "docker/compose.yaml")))
    services = compose["services"]
    served = {}
    for name, service in services.items():
        where = f"compose.yaml {name}"
        if service.get("image") == PLACEREC_IMAGE:
            args = service.get("command", [])
            check_flags(where, args, server_flags)
            test = service.get("healthcheck", {}).get("test", [])
            # A string is run by the shell (CMD-SHELL); a list is ["CMD", ...].
            test = shlex.split(test) if isinstance(test, str) else test[1:] if test[:1] == ["CMD"] else []
            if test[:2] != ["placerec", "health"]:
                fail(where, "no `placerec health` check")
            check_flags(where + " healthcheck", test[2:], health_flags)
            if port_of(flag_value(test, "--server")) != port_of(flag_value(args, "--listen")):
                fail(where, "the health check asks another port than --listen")
            for map_name in (flag_value(args, "--maps") or "").split(","):
                if map_name and flag_value(args, "--role") != "extractor":
                    served[map_name] = (name, port_of(flag_value(args, "--listen")))
            target = flag_value(args, "--extractors")
            if target:
                host, port = target.removeprefix("dns:///").rsplit(":", 1)
                listen = flag_value(services.get(host, {}).get("command", []), "--listen")
                if port_of(listen) != int(port):
                    fail(where, f"--extractors={target} names no extractor service listening there")
    routes_text = open(os.path.join(source, "docker/nginx/compose-routes.conf")).read()
    if routes_of(routes_text) != served:
        fail("compose-routes.conf", f"routes {routes_of(routes_text)} are not the index servers' maps {served}")
    nginx_accepts(source, "compose-routes.conf", routes_text)


def containers_of(document):
    return document.get("spec", {}).get("template", {}).get("spec", {}).get("containers", [])


def check_probes(where, container):
    port = port_of(flag_value(container.get("args", []), "--listen"))
    for probe in ("readinessProbe", "livenessProbe"):
        if container.get(probe, {}).get("grpc", {}).get("port") != port:
            fail(where, f"{probe} is not a gRPC health probe of port {port} (--listen)")


def check_kubernetes(source, server_flags):
    documents = []
    for path in sorted(glob.glob(os.path.join(source, "docker/k8s/*.yaml"))):
        documents += [(os.path.basename(path), d) for d in yaml.safe_load_all(open(path)) if d]
    by_kind = {}
    for file, d in documents:
        by_kind.setdefault(d["kind"], {})[d["metadata"]["name"]] = (file, d)
    services = {name: d for name, (_, d) in by_kind.get("Service", {}).items()}
    served = {}
    for kind in ("Deployment", "StatefulSet"):
        for name, (file, d) in by_kind.get(kind, {}).items():
            for container in containers_of(d):
                if container["image"] != PLACEREC_IMAGE:
                    continue
                where = f"{file} {kind} {name}"
                args = container.get("args", [])
                check_flags(where, args, server_flags)
                check_probes(where, container)
                target = flag_value(args, "--extractors")
                if target:
                    host, port = target.removeprefix("dns:///").rsplit(":", 1)
                    service = services.get(host, {}).get("spec", {})
                    if service.get("clusterIP") != "None" or int(port) not in [p["port"] for p in service.get("ports", [])]:
                        fail(where, f"--extractors={target} names no headless Service with that port")
                if kind == "StatefulSet":
                    maps = (flag_value(args, "--maps") or "").split(",")
                    spec = d["spec"]
                    if len(maps) != 1 or spec.get("replicas") != 1 or not spec.get("volumeClaimTemplates"):
                        fail(where, "an index StatefulSet serves one map (--maps), with one pod and a volume claim")
                    if services.get(spec.get("serviceName"), {}).get("spec", {}).get("clusterIP") != "None":
                        fail(where, "its serviceName is no headless Service")
                    served[maps[0]] = (f"{name}-0.{spec.get('serviceName')}", port_of(flag_value(args, "--listen")))
    autoscalers = by_kind.get("HorizontalPodAutoscaler", {})
    if not autoscalers:
        fail("docker/k8s", "no HorizontalPodAutoscaler")
    for name, (file, d) in autoscalers.items():
        target = d["spec"]["scaleTargetRef"]
        if target["name"] not in by_kind.get(target["kind"], {}):
            fail(f"{file} {name}", f"scales {target['kind']} {target['name']}, which is not in the manifests")
        if [m["resource"]["name"] for m in d["spec"].get("metrics", [])] != ["cpu"]:
            fail(f"{file} {name}", "does not scale on CPU")
    for name, (file, d) in by_kind.get("ConfigMap", {}).items():
        routes_text = d["data"].get("routes.conf", "")
        if routes_of(routes_text) != served:
            fail(f"{file} {name}", f"routes {routes_of(routes_text)} are not the index servers' maps {served}")
        nginx_accepts(source, f"{file} {name}", routes_text)


def main():
    source, bin_dir = sys.argv[1], sys.argv[2]
    server_flags = help_flags(os.path.join(bin_dir, "placerec-server"))
    health_flags = help_flags(os.path.join(bin_dir, "placerec"), "health")
    check_compose(source, server_flags, health_flags)
    check_kubernetes(source, server_flags)
    for failure in failures:
        print("FAIL", failure)
    if failures:
        return 1
    print("compose.yaml and docker/k8s/: every flag in --help, probes, services, routes and nginx -t as expected")
    return 0


if __name__ == "__main__":
    sys.exit(main())
