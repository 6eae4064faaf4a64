# Given after flexaxis.yaml (`--params-file flexaxis.yaml --params-file monitor_overrides.yaml`): a later
# file wins for the same node. A `-p output_dir:=...` would not: rcl files it under `/**`, and the
# node's own entry in flexaxis.yaml (monitor.output_dir) takes precedence over the wildcard.
monitor:
  ros__parameters:
    output_dir: "/runs"
