"""flexaxis_msgs_py: the topic contract of the flexaxis graph.

Topic names (:mod:`.topics`), QoS profiles (:mod:`.qos`), and validated converters
between the standard messages and numpy or dataclasses (:mod:`.convert`). No custom
.msg: the graph speaks trajectory_msgs, sensor_msgs and diagnostic_msgs.
"""
