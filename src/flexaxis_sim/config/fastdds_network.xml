<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS defaults for a 1 kHz reliable stream across hosts (FASTDDS_DEFAULT_PROFILES_FILE=this file).
     A datagram lost on the wire is repaired only after the writer's next heartbeat: at 1 kHz with a
     history of 1000 samples (1 s), the default heartbeat period (3 s) lets lost samples fall out of the
     history before the reader can ask for them again. Heartbeat every 20 ms. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="flexaxis_network_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>20000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
