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
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <participant profile_name="crawler_ros" is_default_profile="true">
            <rtps>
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
    </profiles>
</dds>
