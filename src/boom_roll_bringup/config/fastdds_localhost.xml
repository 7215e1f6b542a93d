<?xml version="1.0" encoding="UTF-8"?>
<!--
  Keeps every DDS socket on 127.0.0.1 (plus shared memory): no multicast, no LAN address.
  The bench, the tests and CI point FASTRTPS_DEFAULT_PROFILES_FILE (and
  FASTDDS_DEFAULT_PROFILES_FILE) at this file. On a vehicle whose nodes talk to other
  computers, leave those variables unset to get Fast DDS's normal network discovery.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>loopback_udp</transport_id>
      <type>UDPv4</type>
      <!-- Without multicast, participants find each other only by the initial peers: the
           unicast ports of participant ids 0..maxInitialPeersRange-1 on 127.0.0.1. Fast DDS's
           default of 4 leaves two participants with ids >= 4 blind to each other (seen: a
           foreign /clock in a domain with more than four participants went unnoticed). -->
      <maxInitialPeersRange>32</maxInitialPeersRange>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="boom_roll_localhost" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>loopback_udp</transport_id>
        <transport_id>shm</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <initialPeersList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </initialPeersList>
        <metatrafficUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </metatrafficUnicastLocatorList>
      </builtin>
      <defaultUnicastLocatorList>
        <locator>
          <udpv4>
            <address>127.0.0.1</address>
          </udpv4>
        </locator>
      </defaultUnicastLocatorList>
    </rtps>
  </participant>
</profiles>
