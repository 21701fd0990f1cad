<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for nodes on different hosts (or network namespaces) of one
  machine: UDPv4 only.  The built-in shared-memory transport is switched off
  (it would join participants through /dev/shm, which network namespaces
  share, so the traffic would never cross the network link), and so is data
  sharing.  Use: FASTRTPS_DEFAULT_PROFILES_FILE=<this file> (scripts/two_hosts.sh).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udpv4_only</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="udpv4_only_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>udpv4_only</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="no_data_sharing_writer" is_default_profile="true">
    <qos>
      <data_sharing>
        <kind>OFF</kind>
      </data_sharing>
    </qos>
  </data_writer>
  <data_reader profile_name="no_data_sharing_reader" is_default_profile="true">
    <qos>
      <data_sharing>
        <kind>OFF</kind>
      </data_sharing>
    </qos>
  </data_reader>
</profiles>
