"""flexaxis_msgs_py: the topic contract of the flexaxis graph.

Topic names (:mod:`.topics`), QoS profiles (:mod:`.qos`), pacing names (:mod:`.pacing`),
validated converters between the standard messages and dataclasses (:mod:`.convert`),
the servo messages' CDR bytes (:mod:`.cdr`), move events and report keys (:mod:`.moves`),
stamps (:mod:`.stamps`), and every input check of the project (:mod:`.checks`). No custom
.msg: the graph speaks trajectory_msgs, sensor_msgs and diagnostic_msgs.

Node infrastructure (spinning, ROS parameter tables) is in :mod:`.runtime`.
"""
