# planner, axis and monitor as three services on one network, sharing one parameter file.
# Build context is the repository root: `docker compose -f docker/compose.yaml up --build`.
x-flexaxis: &flexaxis
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: flexaxis:jazzy
  environment:
    ROS_DOMAIN_ID: "42"
    RMW_IMPLEMENTATION: rmw_fastrtps_cpp
  volumes:
    - ../src/flexaxis_sim/config/flexaxis.yaml:/params/flexaxis.yaml:ro
  networks: [flexaxis]

services:
  axis:
    <<: *flexaxis
    command: ["ros2", "run", "flexaxis_sim", "axis", "--ros-args", "--params-file", "/params/flexaxis.yaml"]
  planner:
    <<: *flexaxis
    command: ["ros2", "run", "flexaxis_planner", "planner", "--ros-args", "--params-file", "/params/flexaxis.yaml"]
    depends_on: [axis]
  monitor:
    <<: *flexaxis
    # The second file sets monitor.output_dir to the mounted /runs (a later file wins; `-p` would not).
    command: ["ros2", "run", "flexaxis_sim", "monitor", "--ros-args", "--params-file", "/params/flexaxis.yaml",
              "--params-file", "/params/monitor_overrides.yaml"]
    volumes:
      - ../src/flexaxis_sim/config/flexaxis.yaml:/params/flexaxis.yaml:ro
      - ../runs:/runs
    depends_on: [planner]

networks:
  flexaxis: {}
