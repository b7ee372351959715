<?xml version="1.0" encoding="UTF-8" ?>
<!--
  railprof: Fast DDS profile that keeps all DDS traffic on this machine.

  * Shared memory carries user data between processes on the host.
  * UDPv4 is restricted to the loopback interface (127.0.0.1) and carries discovery.
  * No multicast: discovery uses unicast to the initial peer 127.0.0.1 only.
  * Built-in transports are disabled, so nothing else is opened.

  Loaded through FASTDDS_DEFAULT_PROFILES_FILE, which railprof_ros.env always sets in the local
  scope, with ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT (never LOCALHOST: rmw_fastrtps would add
  its own UDP transport on every interface). An integrator who wants the nodes on a real network
  sets RAILPROF_DDS_SCOPE=network and uses their own profile.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>railprof_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>railprof_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="railprof_localhost" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>railprof_shm</transport_id>
          <transport_id>railprof_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <!-- An explicit unicast metatraffic locator stops Fast DDS from creating the default
               multicast discovery locator (239.255.0.1). -->
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
