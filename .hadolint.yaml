# hadolint, run by .ci/check-deploy: every finding, down to style, fails.
failure-threshold: style
# Base images may come only from these registries.
trustedRegistries:
  - docker.io
  - gcr.io
