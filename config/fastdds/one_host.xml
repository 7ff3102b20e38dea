<?xml version="1.0" encoding="UTF-8" ?>
<!--
  rsra-hil, every run on one host (`rsra run`, the tests): Fast DDS defaults, except the
  reliable writers' heartbeat every 100 ms (default 3 s).

  A reader acknowledges on a heartbeat. The simulator, after its last step, waits (bounded)
  until every reader acknowledged its last messages, so that the bag has the end of the run;
  with the default period that wait took up to 3 s at the end of every run (measured: a
  0.2-s lockstep run's graph phase 3.42 s -> 0.65 s). Transports, discovery and every ROS
  QoS are untouched: only this profile's timing.

  `rsra run` points FASTDDS_DEFAULT_PROFILES_FILE here unless the caller set it (and
  `--hil netns` replaces it with hil_udp.xml).
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <data_writer profile_name="rsra_one_host_writer" is_default_profile="true">
      <times>
        <heartbeat_period><sec>0</sec><nanosec>100000000</nanosec></heartbeat_period>
      </times>
    </data_writer>
  </profiles>
</dds>
