# checkov, run by .ci/check-deploy on the Dockerfile and on every rendered
# kustomization (deploy/base, deploy/overlays/*). Any failed check fails CI.
# Skipped, each for a reason that holds for this project:
skip-check:
  # Image should use digest: the digest exists only once the release pipeline has pushed the image; overlays pin it then with `images[].digest` (deploy/README.md).
  - CKV_K8S_43
  # Secrets as files, not env: the service reads cursor keys only from PATROL_CURSOR_KEYS (or --cursor-keys); API keys, which have a file setting, are mounted as a file.
  - CKV_K8S_35
  # Dockerfile HEALTHCHECK: the distroless runtime has no shell or HTTP client and the binary no probe command; Kubernetes ignores HEALTHCHECK and probes /healthz and /readyz itself.
  - CKV_DOCKER_2
compact: true
quiet: true
skip-download: true
