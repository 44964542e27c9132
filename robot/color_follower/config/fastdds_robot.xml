<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for the robot: camera, follower and guard share one host.

  A 640x480 rgb8 frame (0.9 MB) is bigger than Fast DDS's default shared-memory segment
  (512 KB), so without this profile it travels as fragmented UDP on loopback, and a best-effort
  subscriber such as the follower loses many frames. A larger segment keeps whole frames in
  shared memory; larger socket buffers help what still goes over UDP (the remote PC).

  Use it on the robot (the launch file sets both variables itself):
    export FASTRTPS_DEFAULT_PROFILES_FILE=<share>/color_follower/config/fastdds_robot.xml  # Humble
    export FASTDDS_DEFAULT_PROFILES_FILE=$FASTRTPS_DEFAULT_PROFILES_FILE                   # Fast DDS 3
  and raise the kernel's cap on socket buffers once:  sudo sysctl -w net.core.rmem_max=4194304
  net.core.wmem_max=4194304 (otherwise the kernel silently keeps its smaller default).
  `colorlab preflight` checks that the variables point at a profile like this one.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>colorlab_shm</transport_id>
        <type>SHM</type>
        <!-- room for several raw frames in flight per participant -->
        <segment_size>8388608</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>colorlab_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="colorlab_robot" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>colorlab_shm</transport_id>
          <transport_id>colorlab_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
