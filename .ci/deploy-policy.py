"""Checks of the rendered Kubernetes manifests that neither the schemas nor
checkov make: that the objects agree with one another and with the service's
configuration contract.

Usage: deploy-policy.py [--with-secrets] [--settings FILE] RENDERED.yaml

--with-secrets: the render must define every Secret and key the pods use
(overlays do; the base leaves the Secret to them).
--settings FILE: the PATROL_* names the binary knows, one a line; every
PATROL_* variable the pods set must be one (the service refuses unknown ones).
"""

import sys

import yaml

problems = []


def check(ok, message):
    if not ok:
        problems.append(message)


def matches(selector, labels):
    return bool(selector) and all(labels.get(k) == v for k, v in selector.items())


def main(argv):
    with_secrets = "--with-secrets" in argv
    settings = None
    if "--settings" in argv:
        with open(argv[argv.index("--settings") + 1]) as f:
            settings = {line.strip() for line in f if line.strip()}
    path = argv[-1]
    with open(path) as f:
        docs = [d for d in yaml.safe_load_all(f) if d]
    by_kind = {}
    for d in docs:
        by_kind.setdefault(d["kind"], []).append(d)
    secrets = {s["metadata"]["name"]: s for s in by_kind.get("Secret", [])}

    deployments = by_kind.get("Deployment", [])
    check(len(deployments) == 1, f"{path}: expected one Deployment, found {len(deployments)}")
    for dep in deployments:
        name = dep["metadata"]["name"]
        replicas = dep["spec"].get("replicas", 1)
        pod = dep["spec"]["template"]
        labels = pod["metadata"]["labels"]
        spec = pod["spec"]
        where = f"{path}: Deployment {name}"
        check(replicas >= 2, f"{where}: replicas {replicas} < 2")
        check(matches(dep["spec"]["selector"]["matchLabels"], labels), f"{where}: selector does not match the pod labels")
        check(spec.get("enableServiceLinks") is False,
              f"{where}: enableServiceLinks must be false (the service refuses unknown PATROL_* variables)")
        check(spec.get("automountServiceAccountToken") is False, f"{where}: automountServiceAccountToken must be false")
        ports = {}
        for c in spec["containers"]:
            cw = f"{where} container {c['name']}"
            for p in c.get("ports", []):
                ports[p["name"]] = p["containerPort"]
            check({"http", "grpc"} <= set(ports), f"{cw}: needs ports named http and grpc")
            env = {e["name"]: e for e in c.get("env", [])}
            for probe in ("startupProbe", "livenessProbe", "readinessProbe"):
                pr = c.get(probe)
                check(pr is not None, f"{cw}: no {probe}")
                if pr:
                    port = (pr.get("httpGet") or pr.get("grpc") or {}).get("port")
                    check(port in ports or port in ports.values(), f"{cw}: {probe} port {port} is no container port")
            if "readinessProbe" in c and "httpGet" in c["readinessProbe"]:
                check(c["readinessProbe"]["httpGet"]["path"] == "/readyz", f"{cw}: HTTP readiness must probe /readyz")
            if "livenessProbe" in c and "httpGet" in c["livenessProbe"]:
                check(c["livenessProbe"]["httpGet"]["path"] == "/healthz", f"{cw}: HTTP liveness must probe /healthz")
            for kind in ("requests", "limits"):
                res = c.get("resources", {}).get(kind, {})
                check({"cpu", "memory"} <= set(res), f"{cw}: resources.{kind} needs cpu and memory")
            sc = c.get("securityContext", {})
            check(sc.get("runAsNonRoot") is True, f"{cw}: runAsNonRoot")
            check(sc.get("readOnlyRootFilesystem") is True, f"{cw}: readOnlyRootFilesystem")
            check(sc.get("allowPrivilegeEscalation") is False, f"{cw}: allowPrivilegeEscalation")
            check(sc.get("capabilities", {}).get("drop") == ["ALL"], f"{cw}: capabilities must drop ALL")
            check(env.get("PATROL_HTTP_ADDR", {}).get("value", "").endswith(f":{ports.get('http')}"),
                  f"{cw}: PATROL_HTTP_ADDR must listen on the http port")
            check(env.get("PATROL_GRPC_ADDR", {}).get("value", "").endswith(f":{ports.get('grpc')}"),
                  f"{cw}: PATROL_GRPC_ADDR must listen on the grpc port")
            drain_ms = int(env.get("PATROL_DRAIN_DELAY_MS", {}).get("value", "0"))
            check(spec.get("terminationGracePeriodSeconds", 30) * 1000 > drain_ms,
                  f"{cw}: terminationGracePeriodSeconds must exceed PATROL_DRAIN_DELAY_MS")
            if settings is not None:
                for n in env:
                    check(not n.startswith("PATROL_") or n in settings, f"{cw}: the service knows no setting {n}")
            # Every secret the container reads is defined, with its key.
            refs = [(e["valueFrom"]["secretKeyRef"]["name"], e["valueFrom"]["secretKeyRef"]["key"])
                    for e in env.values() if "secretKeyRef" in e.get("valueFrom", {})]
            for v in spec.get("volumes", []):
                if "secret" in v:
                    refs += [(v["secret"]["secretName"], i["key"]) for i in v["secret"].get("items", [])]
            check(refs, f"{cw}: reads no Secret (cursor keys and API keys come from one)")
            if with_secrets:
                for sname, key in refs:
                    s = secrets.get(sname)
                    check(s is not None, f"{cw}: Secret {sname} is not in the render")
                    if s is not None:
                        keys = set(s.get("data", {})) | set(s.get("stringData", {}))
                        check(key in keys, f"{cw}: Secret {sname} has no key {key}")

        for svc in by_kind.get("Service", []):
            sw = f"{path}: Service {svc['metadata']['name']}"
            check(matches(svc["spec"].get("selector", {}), labels), f"{sw}: selector does not match the pods")
            for p in svc["spec"]["ports"]:
                check(p.get("targetPort") in ports, f"{sw}: targetPort {p.get('targetPort')} is no named container port")
                check(bool(p.get("appProtocol")), f"{sw}: port {p['name']} has no appProtocol")
        check(any({p["name"] for p in s["spec"]["ports"]} >= {"http", "grpc"} for s in by_kind.get("Service", [])),
              f"{path}: no Service exposes both http and grpc")

        hpas = by_kind.get("HorizontalPodAutoscaler", [])
        check(len(hpas) == 1, f"{path}: expected one HorizontalPodAutoscaler")
        for hpa in hpas:
            ref = hpa["spec"]["scaleTargetRef"]
            check(ref["kind"] == "Deployment" and ref["name"] == name, f"{path}: the HPA scales something else")
            check(hpa["spec"].get("minReplicas", 1) == replicas,
                  f"{path}: HPA minReplicas {hpa['spec'].get('minReplicas')} differs from the Deployment's {replicas}")

        pdbs = by_kind.get("PodDisruptionBudget", [])
        check(len(pdbs) == 1, f"{path}: expected one PodDisruptionBudget")
        for pdb in pdbs:
            check(matches(pdb["spec"]["selector"]["matchLabels"], labels), f"{path}: the PDB selects no pod")
            check(pdb["spec"].get("minAvailable", replicas) < replicas, f"{path}: the PDB would block every drain")

        nps = by_kind.get("NetworkPolicy", [])
        check(len(nps) == 1, f"{path}: expected one NetworkPolicy")
        for np_ in nps:
            check(matches(np_["spec"]["podSelector"]["matchLabels"], labels), f"{path}: the NetworkPolicy selects no pod")
            check(set(np_["spec"].get("policyTypes", [])) == {"Ingress", "Egress"},
                  f"{path}: the NetworkPolicy must govern Ingress and Egress")
            allowed = {p["port"] for rule in np_["spec"].get("ingress", []) for p in rule.get("ports", [])}
            check(allowed == {ports.get("http"), ports.get("grpc")},
                  f"{path}: the NetworkPolicy must admit exactly the http and grpc ports, admits {sorted(allowed)}")
            check(all(rule.get("ports") for rule in np_["spec"].get("ingress", [])),
                  f"{path}: an ingress rule without ports admits every port")

    for msg in problems:
        print(f"FAIL {msg}")
    if not problems:
        print(f"ok   {path}: {len(docs)} objects agree")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
