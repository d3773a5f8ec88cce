<?xml version="1.0" encoding="UTF-8"?>
<!--
  teleop-slave on its own host: the Fast DDS settings the executable applies in code
  (common/transport, netem), written as a Fast DDS 2.x XML profile for users who configure Fast
  DDS through XML (README "Two hosts"; docs/design.md#deployment). The two hosts:

    master  172.28.77.2   this file: the initial peer
    slave   172.28.77.3   this file: the interface whitelist

  These are the addresses of deploy/docker/docker-compose.yml. On real hosts replace them with
  the hosts' own addresses, here and in master.xml, the same ones the command lines take: the
  master's interface is its own address and its peer the slave's, and the other way round.

  - UDPv4 only: the built-in transports (UDPv4 + shared memory) are off, so no sample bypasses
    the network (the executables chain their netem shim over this same UDPv4 descriptor);
  - unicast discovery: the other host is the initial peer, no multicast is needed (UDP ports
    7400 + 250 * domain + {0, 1, 10 + 2p, 11 + 2p} must be open between the hosts);
  - state topics BEST_EFFORT, KEEP_LAST 1, data sharing off; the session topic RELIABLE,
    TRANSIENT_LOCAL, so a late joiner still sees the other side's digest;
  - the state topics' DDS deadline and AUTOMATIC liveliness lease are the safety layer's watchdog
    ages, which depend on the scenario (the incoming link's delay bound + 0.5 s): the values
    here are Case 1's (deploy/scenarios/case1_free_motion.pbtxt: the slave's 1.937 s, the
    master's 1.737 s), for another scenario see "watchdog_age_s" in a run's side.json.

  tests/system/test_profiles.cpp loads this file with Fast DDS's XMLProfileManager and checks it
  against the QoS of the entities the real endpoint creates (transport, discovery, every writer
  and reader).

  Nothing here is a default profile (is_default_profile="false"): the executables set the same
  in code, with their netem shim chained over UDPv4, and a second, plain UDPv4 transport next to
  it would let samples skip the shim. Other applications load the profiles by name, e.g. create_participant_with_profile(42, "teleop_slave_participant").
  Fast DDS 2.9 (Debian 12) loads these profiles; they validate against the profiles schema of Fast
  DDS 2.10 to 2.14 (resources/xsd/fastRTPS_profiles.xsd). The 2.9 schema itself lists <id> in
  userTransports and no data_writer/data_reader, but the 2.9 parser wants <transport_id> and
  takes data_writer/data_reader (the names the later schemas use), so they are written that way.
  The topic names are set by the code that creates the topics, not in these profiles.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>teleop_udpv4_slave</transport_id>
        <type>UDPv4</type>
        <!-- Only this host's address on the link to the master. -->
        <interfaceWhiteList>
          <address>172.28.77.3</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="teleop_slave_participant" is_default_profile="false">
      <domainId>42</domainId>
      <rtps>
        <name>teleop-slave</name>
        <builtin>
          <avoid_builtin_multicast>true</avoid_builtin_multicast>
          <!-- The master host; Fast DDS tries its first participant ports there. -->
          <initialPeersList>
            <locator>
              <udpv4>
                <address>172.28.77.2</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>teleop_udpv4_slave</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Topic teleop_slave_state (teleop::JointState): this side's state, 1 kHz. -->
    <data_writer profile_name="teleop_slave_state_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <!-- The code keeps Fast DDS's DataWriterQos default here; the state readers ask for
             VOLATILE, so no late joiner is sent an old sample. -->
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <!-- The safety layer's DDS deadline and liveliness (Case 1): the master's watchdog age,
             its incoming (backward) link's 99.9 % delay quantile + 0.5 s = 1.737024844 s
             (docs/safety.md#the-watchdogs-age); announcements at a quarter. -->
        <deadline>
          <period>
            <sec>1</sec>
            <nanosec>737024844</nanosec>
          </period>
        </deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration>
            <sec>1</sec>
            <nanosec>737024844</nanosec>
          </lease_duration>
          <announcement_period>
            <sec>0</sec>
            <nanosec>434256211</nanosec>
          </announcement_period>
        </liveliness>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_writer>

    <!-- Topic teleop_master_state (teleop::JointState): the master's state, delayed by the link. -->
    <data_reader profile_name="teleop_master_state_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <!-- This side's watchdog age (Case 1): the forward link's 99.9 % delay quantile + 0.5 s. -->
        <deadline>
          <period>
            <sec>1</sec>
            <nanosec>937024844</nanosec>
          </period>
        </deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration>
            <sec>1</sec>
            <nanosec>937024844</nanosec>
          </lease_duration>
        </liveliness>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_reader>

    <!-- Topic teleop_session (teleop::SessionInfo): each side's digest (DOF, controller,
         scenario hash) and the common start time. -->
    <data_writer profile_name="teleop_session_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_writer>

    <data_reader profile_name="teleop_session_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>2</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_reader>
  </profiles>
</dds>
