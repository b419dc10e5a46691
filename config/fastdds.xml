<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile of the MPD rig (FASTDDS_DEFAULT_PROFILES_FILE, set by
  scripts/env.sh unless you set your own). Two changes from Fast DDS's defaults:
  - every participant announces itself every 0.5 s instead of every 3 s. A node that starts
    after the others have sent their initial announcements (a controller of your own that is
    slow to start, a restarted node, a ros2 command) is otherwise matched only at their next
    announcement: a controller started 2 s late is matched 0.6 s after it is up instead of
    2.5 s (perf/bench_startup.py). The lease stays at its default (20 s).
  - every data reader asks a newly matched writer for what it has missed 1 ms after the
    match instead of 70 ms. A publisher that sends once on its first match and leaves 0.1 s
    later (ros2 topic pub with its once flag) often sends before the reader has matched it,
    and the reader drops that sample; it comes again only when the reader asks for it, which
    under load came 80-100 ms after the publish with 70 ms and 5-36 ms with 1 ms: inside the
    publisher's 0.1 s.
  QoS still comes from the nodes, not from this file.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="mpd_rig_participant" is_default_profile="true">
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
    <data_reader profile_name="mpd_rig_reader" is_default_profile="true">
      <times>
        <initial_acknack_delay>
          <sec>0</sec>
          <nanosec>1000000</nanosec>
        </initial_acknack_delay>
      </times>
    </data_reader>
  </profiles>
</dds>
