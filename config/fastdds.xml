<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile of the MPD rig (FASTDDS_DEFAULT_PROFILES_FILE, set by
  scripts/env.sh unless you set your own). One change from Fast DDS's defaults: every
  participant announces itself every 0.5 s instead of every 3 s. A node that starts after
  the others have sent their initial announcements (a controller of your own that is slow to
  start, a restarted node, a ros2 command) is otherwise matched only at their next
  announcement: a controller started 2 s late is matched 0.6 s after it is up instead of 2.5 s
  (perf/bench_startup.py). The lease stays at its default (20 s), and QoS still comes
  from the nodes, not from this file.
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
  </profiles>
</dds>
