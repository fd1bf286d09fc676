<?xml version="1.0" encoding="UTF-8"?>
<!--
  trl-ros default Fast DDS profile: every DDS socket on the loopback interface only (docs/network.md).

  env.sh points FASTRTPS_DEFAULT_PROFILES_FILE (the name Fast DDS 2.x reads; Jazzy ships 2.14) and
  FASTDDS_DEFAULT_PROFILES_FILE (the Fast DDS 3.x name) here unless the user set them or TRL_NETWORK=multi-host,
  with ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT: discovery is this file's. (With LOCALHOST, rmw_fastrtps adds
  an SHM and a UDPv4 transport of its own, the latter on all interfaces, next to these.)
  The builtin transports are off: otherwise Fast DDS adds its default UDPv4 transport, on 0.0.0.0 and the LAN
  address, next to ours. What is left:
    - shared memory (SHM): files in /dev/shm, no network socket; data between processes on this host;
    - UDPv4 bound to 127.0.0.1 only (interfaces allowlist, Fast DDS >= 2.14; interfaceWhiteList is deprecated
      there and gone in 3.x), up to 32 participants (processes) per domain found by initial peers;
  and discovery by unicast on loopback: metatraffic locator and initial peer 127.0.0.1, so no multicast.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>trl_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>trl_udp_loopback</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaces>
          <allowlist>
            <interface name="127.0.0.1"/>
          </allowlist>
        </interfaces>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="trl_loopback" is_default_profile="true">
      <rtps>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>trl_shm</transport_id>
          <transport_id>trl_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
