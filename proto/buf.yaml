version: v2
modules:
  - path: .
lint:
  use:
    - STANDARD
    - COMMENTS
  # The contract names the service PatrolPlanner (DESIGN.md).
  service_suffix: Planner
breaking:
  use:
    - FILE
