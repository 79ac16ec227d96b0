<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile of crawler_ros (env.sh, the harness and the launch file point
  FASTRTPS_DEFAULT_PROFILES_FILE to it). docs/reliability.md, "Discovery".

  Fast DDS 2.14 sends a new participant's first announcement before the participant
  listens (RTPSParticipantImpl::enable: PDP first, RegisterReceiver after). The running
  participants answer it at once, the answer is thrown away, and they answer the
  repeats no more (a DATA(p) already processed). So the newcomer learns of them only at
  their next periodic announcement: up to leaseAnnouncement later, 3 s by default, and
  3 s more for each announcement lost. Announcing every 0.5 s bounds that at 0.5 s.
  rmw_fastrtps with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST sets its own transports and
  initial peers and keeps this discovery_config.

  The data goes over UDP on 127.0.0.1, not shared memory (defaultUnicastLocatorList: the
  locators every reader and writer announces; rmw's LOCALHOST setup adds the SHM
  transport but leaves these alone, so no endpoint offers a SHM locator). Fast DDS 2.14's
  SHM after a SIGKILL wedges running writers for good (eProsima/Fast-DDS#6485: a port's
  recovery locks a mutex it holds) or leaves the restarted reader deaf; over UDP a killed
  peer leaves nothing behind. docs/reliability.md, Faults.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <participant profile_name="crawler_ros" is_default_profile="true">
            <rtps>
                <defaultUnicastLocatorList>
                    <locator>
                        <udpv4>
                            <address>127.0.0.1</address>
                        </udpv4>
                    </locator>
                </defaultUnicastLocatorList>
                <builtin>
                    <discovery_config>
                        <leaseAnnouncement>
                            <sec>0</sec>
                            <nanosec>500000000</nanosec>
                        </leaseAnnouncement>
                    </discovery_config>
                </builtin>
            </rtps>
        </participant>
        <!--
          A reliable writer sends a heartbeat every 0.1 s, not Fast DDS's 3 s: a sample the
          transport drops (UDP loopback under load) holds every later one back at the reader
          until it is repaired, which the reader asks for on a heartbeat. With 3 s a killed
          recorder's bag ended 1.8 s before the kill while it had odometry up to 0.19 s before
          it: its setpoints were held back (docs/reliability.md, Faults).
        -->
        <publisher profile_name="crawler_ros_writers" is_default_profile="true">
            <times>
                <heartbeatPeriod>
                    <sec>0</sec>
                    <nanosec>100000000</nanosec>
                </heartbeatPeriod>
            </times>
        </publisher>
    </profiles>
</dds>
