<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for the robot: camera, follower and guard share one host.

  Fast DDS (2.6 in Humble) cuts every sample into pieces of at most 65,500 bytes, whatever the
  segment size, and each process writes the pieces it publishes into its own shared-memory
  segment (512 KB by default). A 640x480 rgb8 frame is 0.9 MB: it does not fit the camera
  process's default segment, and a best-effort subscriber such as the follower loses most
  frames. With this profile the segment holds several frames, and they arrive.

  So the process that must load it is the camera's (the publisher of the frames); the
  follower needs it only for the debug images it publishes. Put both lines in ~/.bashrc on the
  robot, so every process started from a shell loads it, the camera driver included:
    export FASTRTPS_DEFAULT_PROFILES_FILE=<share>/color_follower/config/fastdds_robot.xml  # Humble
    export FASTDDS_DEFAULT_PROFILES_FILE=$FASTRTPS_DEFAULT_PROFILES_FILE                   # Fast DDS 3
  The launch file sets them for the follower and the guard only. The larger socket buffers help
  what goes over UDP (to the remote PC); raise the kernel's cap once, or it silently keeps its
  smaller default:  sudo sysctl -w net.core.rmem_max=4194304 net.core.wmem_max=4194304
  `ros2 run color_follower preflight` checks that the variables point at a profile like this one.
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
