<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS settings of afc_ros's processes (afc_ros/system/dds.py loads this file unless
     FASTRTPS_DEFAULT_PROFILES_FILE is set).  Only the reliability protocol's timing and the
     participants' data locators change; every ROS QoS (history, depth, reliability,
     durability) still comes from the code.

     Fast DDS sends a reliable writer's periodic heartbeat every 3 s by default, and a reader
     asks for a missing sample (and acknowledges what it has) only in answer to a heartbeat.
     At 1 kHz a sample dropped on the way (a receive thread preempted, a full shared-memory
     port) is then repaired only after 3 s, long after a 1000-deep history overwrote it: lost.
     And wait_for_all_acked, the lockstep loop's back-pressure, would wait 3 s each time.
     With a 10 ms heartbeat both take about 10 ms (doc/ros_interfaces.md, "Back-pressure").
     A writer sends periodic heartbeats only while something is unacknowledged.

     The participants' data goes over UDP (any interface), not shared memory: their default
     unicast locators are UDPv4 only, so a participant opens no shared-memory port of its own.
     Fast DDS 2.14 (Jazzy's) names a participant's shared-memory port after its participant
     id, which a process started after another was killed (SIGKILL, a crash) takes over with
     the same number.  Writers still sending to the dead participant (it stays matched for its
     lease) open that port while the new process creates it, find it half-made or "zombie", and
     remove it: the new process then listens on a segment no longer under that name, the writer
     writes into its own, and nothing of that writer ever arrives, though both ends are matched.
     A restarted controller_node waited so for the plant's states, or for the reference, for
     good (test_faults, beside a busy core; Fast DDS issues #5053 and #5469, PR #4737).  UDP
     ports have no such state: the kernel frees them with the process.  rmw_fastrtps's
     ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST adds a shared-memory transport whatever this file
     says, hence the locators rather than the transports: the transport stays, used only to
     send to other packages' participants that announce shared-memory locators (they reach
     these over UDP).  The cost, measured (bench_ros's functions, 2-core machine, shared memory
     against UDP, two runs each): cross-process round trip 278-323 against 260-318 us quiet,
     296-303 against 316-325 us beside a busy core; three-process lockstep step 432-581 against
     445-461 us quiet, 582-592 against 608-661 us beside a busy core; real time held 0.0-0.7 %
     of the steps either way, no trip. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="afc_ros_participant" is_default_profile="true">
    <rtps>
      <defaultUnicastLocatorList>
        <locator>
          <udpv4/>
        </locator>
      </defaultUnicastLocatorList>
    </rtps>
  </participant>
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
