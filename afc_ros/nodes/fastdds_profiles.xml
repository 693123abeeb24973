<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS settings of afc_ros's processes (afc_ros/nodes/dds.py loads this file unless
     FASTRTPS_DEFAULT_PROFILES_FILE is set).  Only the reliability protocol's timing changes;
     every ROS QoS (history, depth, reliability, durability) still comes from the code.

     Fast DDS sends a reliable writer's periodic heartbeat every 3 s by default, and a reader
     asks for a missing sample (and acknowledges what it has) only in answer to a heartbeat.
     At 1 kHz a sample dropped on the way (a receive thread preempted, a full shared-memory
     port) is then repaired only after 3 s, long after a 1000-deep history overwrote it: lost.
     And wait_for_all_acked, the lockstep loop's back-pressure, would wait 3 s each time.
     With a 10 ms heartbeat both take about 10 ms (doc/ros_interfaces.md, "Back-pressure").
     A writer sends periodic heartbeats only while something is unacknowledged. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="afc_ros_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="afc_ros_reader" is_default_profile="true">
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>
</profiles>
