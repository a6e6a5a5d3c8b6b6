<?xml version="1.0" encoding="UTF-8" ?>
<!-- navloop's Fast DDS defaults for the processes it starts (used unless FASTRTPS_DEFAULT_PROFILES_FILE
     is already set). The transport is chosen by FASTDDS_BUILTIN_TRANSPORTS (nodes/rosenv.py).

     Participants are never dropped for silence (lease duration infinite). Fast DDS's default lease is
     20 s: a process paused longer (SIGSTOP, a debugger, swap, a starved core) was dropped by the others
     and, once it resumed, rediscovered as a new participant. Its VOLATILE readers and writers were
     matched afresh, so what was published between the drop and the new match never arrived: the
     lock-step flow control then waited for those messages forever. A navloop process that dies is seen
     by the launcher (process exit), which stops the run; a graceful exit still unregisters at once.
     Other processes joining a run (navloop env) keep the default lease, so a run drops them when they die.

     A reliable writer retransmits a lost sample only when a reader answers its heartbeat with a NACK;
     Fast DDS's default heartbeat period is 3 s, so a lost sample in a burst stalled the whole lock-step
     pipeline for seconds. 20 ms heartbeats and prompt NACKs bound that stall. QoS policies still come
     from the code (RMW_FASTRTPS_USE_QOS_FROM_XML is not set). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="navloop_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>DURATION_INFINITY</sec></leaseDuration>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <publisher profile_name="navloop_default_publisher" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
    </publisher>
    <subscriber profile_name="navloop_default_subscriber" is_default_profile="true">
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
    </subscriber>
  </profiles>
</dds>
