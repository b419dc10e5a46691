<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile of the MPD rig (FASTDDS_DEFAULT_PROFILES_FILE, set by
  scripts/env.sh unless you set your own). One change from Fast DDS's defaults: every
  participant announces itself every 0.5 s instead of every 3 s. A node that starts after
  another has sent its initial announcements (the controller imports for about a second) is
  otherwise matched only at the next announcement; with this profile the rig's processes match
  about 2.5 s sooner (benchmarks/bench_startup.py). The lease stays at its default (20 s), and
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
  </profiles>
</dds>
