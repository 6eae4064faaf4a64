# flexaxis on the official ROS 2 Jazzy image: colcon-builds the three packages.
# The build step is the same `colcon build` that test/workspace/test_colcon_layout.py runs.
FROM ros:jazzy

RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      python3-pip python3-numpy python3-scipy python3-matplotlib python3-yaml \
      ros-jazzy-rmw-fastrtps-cpp \
 && rm -rf /var/lib/apt/lists/*
# Not packaged by Ubuntu/ROS for Python: the versions pinned in requirements.lock.
RUN pip3 install --no-cache-dir --break-system-packages ruckig==0.19.4 mcap==1.6.0

WORKDIR /ws
COPY src/ src/
RUN . /opt/ros/jazzy/setup.sh \
 && colcon build --base-paths src --build-base build --install-base install

COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ros2", "run", "flexaxis_planner", "planner"]
